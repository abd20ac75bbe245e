# nn: GRU inference (float and fixed point), the weights file format and the
# network's feature vector and feature files. No CAN or threads; the only files
# are the weights file (loaded at start-up) and the feature-file writer used by
# the off-car tools.
velest_module(nn STATIC src/weights.cpp src/gru.cpp src/gru_fixed.cpp src/feature_file.cpp)
target_link_libraries(velest_nn PUBLIC velest_platform velest_numerics Eigen3::Eigen)

# bench_gru: one time step of each variant (bench preset).
velest_add_benchmark(bench_gru SOURCES bench/bench_gru.cpp LIBS velest_nn)
