# The UR5 simulator behind `lamina sim ur5` (and the adapter's tests): real-time interface,
# script reception, dashboard, motion, grinding. Protocol code is the adapter's (shared layers).
add_library(lamina_ur5_sim STATIC
  ur5_simulator.cpp
  grinding_model.cpp
  ur5_kinematics.cpp
  realtime.cpp
  rtde_server.cpp)
add_library(lamina::ur5_sim ALIAS lamina_ur5_sim)
target_include_directories(lamina_ur5_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(lamina_ur5_sim PUBLIC lamina::ur5_adapter lamina::imaging lamina::core Eigen3::Eigen Threads::Threads
                      PRIVATE lamina::warnings)
