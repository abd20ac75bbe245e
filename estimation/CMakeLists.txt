# estimation: the Mixed Kalman Filter and its inputs (typed sensor samples,
# the 200 Hz zero-order hold). Plain math: no CAN, threads or files.
velest_module(estimation INTERFACE)
target_link_libraries(velest_estimation INTERFACE velest_platform velest_numerics Eigen3::Eigen)
