# estimation: the Mixed Kalman Filter and its inputs (typed sensor samples,
# the 200 Hz zero-order hold). Plain math: no CAN, threads or files.
velest_module(estimation STATIC src/zoh.cpp src/mkf.cpp src/tyre_model.cpp)
target_link_libraries(velest_estimation PUBLIC velest_platform velest_numerics Eigen3::Eigen)

# bench_mkf: one 5 ms step (predict + every update) of the MKF.
velest_add_benchmark(bench_mkf SOURCES bench/bench_mkf.cpp LIBS velest_estimation)
