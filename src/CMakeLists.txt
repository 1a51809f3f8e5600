# One library per stage of the data flow:
#   core (filter, header-only) -> io (formats) -> config (configuration files)
#   -> estimation / sim / eval -> report (figures, gnuplot, the report page).

add_library(spinroll_core INTERFACE)
target_include_directories(spinroll_core INTERFACE
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(spinroll_core INTERFACE Eigen3::Eigen)
target_compile_features(spinroll_core INTERFACE cxx_std_20)

function(spinroll_library name)
  add_library(${name} ${ARGN})
  target_include_directories(${name}
    PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
    PRIVATE ${PROJECT_SOURCE_DIR}/src)
  target_link_libraries(${name} PUBLIC spinroll_core PRIVATE $<BUILD_INTERFACE:spinroll_warnings>)
  set_target_properties(${name} PROPERTIES POSITION_INDEPENDENT_CODE ON)
endfunction()

spinroll_library(spinroll_io
  io/error.cpp io/temporary_files.cpp io/csv_reader.cpp io/sensor_log.cpp io/number_format.cpp io/number_text.cpp
  io/atomic_file.cpp io/staged_output.cpp io/binary_estimate.cpp io/estimate_file.cpp io/estimate_reader.cpp
  io/log_writer.cpp io/toml_reader.cpp io/units.cpp io/bounded_read.cpp)
# spinroll import (docs/import.md): the map, the CSV and binary record sources, the driver.
target_sources(spinroll_io PRIVATE io/import/map.cpp io/import/csv_source.cpp
                                   io/import/binary_source.cpp io/import/import.cpp)
target_link_libraries(spinroll_io PRIVATE FastFloat::fast_float tomlplusplus::tomlplusplus)
# Sample instants rebuilt from arrival stamps (timing/restamp.hpp), on the log's rows.
target_sources(spinroll_io PRIVATE timing/restamp.cpp)

# Settings and scenario structs have small implementations (validate) shared by their loaders.
spinroll_library(spinroll_estimation_settings estimation/settings.cpp)
spinroll_library(spinroll_sim_model sim/scenario.cpp)

# The configuration files: the estimator's (one table of its keys) and the scenario, read
# with io's TOML reader and units into the settings and scenario structs.
spinroll_library(spinroll_config config/estimator_keys.cpp config/estimator_config.cpp
  config/scenario_file.cpp)
target_link_libraries(spinroll_config PUBLIC spinroll_io spinroll_estimation_settings spinroll_sim_model
                                      PRIVATE tomlplusplus::tomlplusplus)

spinroll_library(spinroll_estimation
  estimation/robust_noise.cpp estimation/noise_survey.cpp estimation/tuning.cpp estimation/roll_estimator.cpp estimation/time_line.cpp estimation/baselines.cpp estimation/any_estimator.cpp
  sources/fusion.cpp sources/gyro/fusion.cpp sources/magnetometer/fusion.cpp sources/optical/fusion.cpp
  sources/accelerometer/fusion.cpp
  estimation/estimate_log.cpp estimation/plausibility.cpp estimation/read_ahead_source.cpp estimation/restamped_source.cpp estimation/segments.cpp estimation/smoother.cpp estimation/stream_estimator.cpp sources/optical/model.cpp calibration/ellipse_fit.cpp)
target_link_libraries(spinroll_estimation PUBLIC spinroll_io spinroll_estimation_settings)

spinroll_library(spinroll_sim sim/simulator.cpp sim/rigid_body.cpp sim/sensors.cpp sim/fields.cpp
  sim/earth.cpp)
target_link_libraries(spinroll_sim PUBLIC spinroll_io spinroll_sim_model)
target_link_libraries(spinroll_sim PRIVATE GeographicLib::GeographicLib)

spinroll_library(spinroll_eval eval/encoder_edges.cpp eval/estimate_cursor.cpp eval/evaluate.cpp
  eval/plot_data.cpp eval/calibration_data.cpp eval/consistency_data.cpp
  eval/allan.cpp)
target_link_libraries(spinroll_eval PUBLIC spinroll_io spinroll_config spinroll_estimation)

# Monte Carlo campaigns: runs simulated, estimated and scored in memory, on threads.
find_package(Threads REQUIRED)
spinroll_library(spinroll_campaign campaign/campaign.cpp campaign/run.cpp campaign/results.cpp
  campaign/runner.cpp)
target_link_libraries(spinroll_campaign PUBLIC spinroll_sim spinroll_estimation spinroll_io spinroll_config
                                        PRIVATE tomlplusplus::tomlplusplus Threads::Threads)

# The figures (what a figure is, the named figures composed from the eval data and the
# campaign's results) and their gnuplot backend; the report page and its runner.
spinroll_library(spinroll_report report/figure.cpp report/gnuplot.cpp report/figures.cpp
  report/calibration_figure.cpp report/allan_figure.cpp report/consistency_figure.cpp
  report/report_run.cpp report/report_settings.cpp report/report_html.cpp report/runner.cpp
  report/campaign_figures.cpp)
target_link_libraries(spinroll_report PUBLIC spinroll_eval spinroll_campaign spinroll_io spinroll_config
                                      spinroll_estimation)

add_library(spinroll INTERFACE)
target_link_libraries(spinroll INTERFACE spinroll_core spinroll_io spinroll_config spinroll_estimation spinroll_sim
                                         spinroll_eval spinroll_report spinroll_campaign)
add_library(spinroll::spinroll ALIAS spinroll)

install(TARGETS spinroll spinroll_core spinroll_io spinroll_config spinroll_estimation_settings spinroll_sim_model
                spinroll_estimation spinroll_sim spinroll_eval spinroll_report spinroll_campaign
        EXPORT spinrollTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
