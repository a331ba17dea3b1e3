# The NDI tracker simulator behind `lamina sim ndi` (and the adapter's tests): the Combined API
# over a pseudo-terminal or TCP, built on the adapter's own protocol layer (CRC, replies, ROMs).
add_library(lamina_ndi_sim STATIC ndi_sim.cpp)
add_library(lamina::ndi_sim ALIAS lamina_ndi_sim)
target_include_directories(lamina_ndi_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(lamina_ndi_sim PUBLIC lamina::core Eigen3::Eigen Threads::Threads
                      PRIVATE lamina::ndi_adapter nlohmann_json::nlohmann_json lamina::warnings)
