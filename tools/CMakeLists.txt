# Offline tools: identification, plots, the lcm-spy launcher, the robot runner.

add_subdirectory(identify)

# softwalk-log-export LOG --csv DIR: the only tool that reads binary logs.
add_executable(softwalk-log-export softwalk_log_export.cpp)
target_link_libraries(softwalk-log-export PRIVATE softwalk_telemetry CLI11::CLI11 softwalk_warnings)

# softwalk-plot LOG --out DIR: the paper's Fig. 8 from a log (Python, numpy, matplotlib),
# copied next to softwalk-log-export, which it runs first.
foreach(f softwalk-plot softwalk_plot.py)
  configure_file(${f} ${CMAKE_CURRENT_BINARY_DIR}/${f} COPYONLY)
endforeach()

# softwalk-campaign SPEC --out DIR: campaigns of softwalk-sim runs on GNU parallel or a Slurm
# job array (Python, yaml, matplotlib), copied here: it finds softwalk-sim in ../sim/.
foreach(f softwalk-campaign softwalk_campaign.py)
  configure_file(${f} ${CMAKE_CURRENT_BINARY_DIR}/${f} COPYONLY)
endforeach()

add_subdirectory(robot)
add_subdirectory(robot_setup)
add_subdirectory(fuzz)
