# tools/train: PyTorch training (Python, Debian's /usr/bin/python3) and
# velest-nn, the C++ side the Python tools and tests call: the signal tables,
# model info, and running a weights file over a feature file exactly as the
# app's network does (float or fixed point).
add_executable(velest-nn velest_nn.cpp)
target_link_libraries(velest-nn PRIVATE velest_nn velest_warnings)
