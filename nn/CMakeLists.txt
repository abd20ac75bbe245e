# nn: GRU inference (float and fixed point), the weights file format and the
# network's feature vector. No CAN, threads or files beyond loading weights.
velest_module(nn INTERFACE)
target_link_libraries(velest_nn INTERFACE velest_platform velest_numerics Eigen3::Eigen)
