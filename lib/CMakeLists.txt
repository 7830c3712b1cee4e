# loopsmith::runtime: what runs inside the control loop. Eigen only, no allocation after
# construction, never includes core.
add_library(loopsmith_runtime
  src/runtime/biquad.cpp
  src/runtime/servo_comp.cpp
  src/runtime/executive.cpp
  src/runtime/udp_packet.cpp
  src/runtime/udp_io.cpp
)
add_library(loopsmith::runtime ALIAS loopsmith_runtime)
set_target_properties(loopsmith_runtime PROPERTIES EXPORT_NAME runtime OUTPUT_NAME loopsmith_runtime
                      POSITION_INDEPENDENT_CODE ON)
target_include_directories(loopsmith_runtime PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(loopsmith_runtime PUBLIC Eigen3::Eigen PRIVATE $<BUILD_INTERFACE:loopsmith_warnings>)

# loopsmith::core: everything offline.
add_library(loopsmith_core
  src/error.cpp
  src/detail/dense.cpp
  src/lti/axis_search.cpp
  src/lti/discrete_transfer_function.cpp
  src/lti/discretize.cpp
  src/lti/margins.cpp
  src/lti/polynomial.cpp
  src/lti/real_roots.cpp
  src/lti/state_space.cpp
  src/lti/transfer_function.cpp
  src/lti/zpk.cpp
  src/model/discrete_compensator.cpp
  src/model/gains.cpp
  src/model/hydraulic_joint.cpp
  src/model/log_table.cpp
  src/model/nonlinearity.cpp
  src/model/plant.cpp
  src/model/plant_fit.cpp
  src/model/rig.cpp
  src/io/atomic_file.cpp
  src/io/basesensor_gains.cpp
  src/io/compensator_file.cpp
  src/io/frf_csv.cpp
  src/io/gain_file.cpp
  src/io/log_csv.cpp
  src/io/log_mat.cpp
  src/io/nonlinearity_spec.cpp
  src/io/plant_set.cpp
  src/io/signals_csv.cpp
  src/io/svg.cpp
  src/io/trajectory_spec.cpp
  src/io/toml_util.cpp
  src/io/units.cpp
  src/ident/excitation.cpp
  src/ident/fit.cpp
  src/ident/friction_bootstrap.cpp
  src/ident/friction_fit.cpp
  src/ident/frf.cpp
  src/ident/hydraulic_fit.cpp
  src/ident/rig_sim.cpp
  src/sim/fine_motion.cpp
  src/sim/hydraulic_joint.cpp
  src/sim/arm_sim.cpp
  src/sim/joint_sim.cpp
  src/sim/replay_io.cpp
  src/sim/titan_arm.cpp
  src/session/arm_backends.cpp
  src/session/servo_session.cpp
  src/analysis/cycle_simulation.cpp
  src/analysis/drive.cpp
  src/analysis/friction_from_cycle.cpp
  src/analysis/limit_cycle.cpp
  src/analysis/limit_cycle_analysis.cpp
  src/analysis/nichols.cpp
  src/analysis/uncertainty.cpp
  src/analysis/qft.cpp
  src/design/basesensor_tuning.cpp
  src/design/compensator_design.cpp
  src/design/synthesis.cpp
  src/report/basesensor_report.cpp
  src/report/design_report.cpp
  src/report/drive_report.cpp
  src/report/ident_report.cpp
  src/report/intervals.cpp
  src/report/limit_cycle_report.cpp
  src/report/nichols_report.cpp
  src/report/run_report.cpp
)
add_library(loopsmith::core ALIAS loopsmith_core)
set_target_properties(loopsmith_core PROPERTIES EXPORT_NAME core OUTPUT_NAME loopsmith_core
                      POSITION_INDEPENDENT_CODE ON)
target_include_directories(loopsmith_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(loopsmith_core
  PUBLIC loopsmith_runtime Eigen3::Eigen fmt::fmt Threads::Threads
  PRIVATE Ceres::ceres ${NLOPT_LIBRARIES} tomlplusplus::tomlplusplus nlohmann_json::nlohmann_json
          FastFloat::fast_float ${CMAKE_DL_LIBS} $<BUILD_INTERFACE:loopsmith_warnings>)
target_compile_definitions(loopsmith_core PRIVATE LOOPSMITH_VERSION="${PROJECT_VERSION}")
# matio's header only: the library itself is opened when a MAT-file is read (src/io/log_mat.cpp).
target_include_directories(loopsmith_core SYSTEM PRIVATE ${MATIO_INCLUDE_DIRS})
set_source_files_properties(src/io/log_mat.cpp PROPERTIES COMPILE_DEFINITIONS
                            "LOOPSMITH_MATIO_SONAME=\"${LOOPSMITH_MATIO_SONAME}\"")
# src/detail/dense.cpp holds nothing but the one instantiation of each of Eigen's dense
# decompositions (QZ, Schur, Pade exponential, LU, QR, SVD). A sanitizer build compiles it with
# AddressSanitizer but without UBSan: UBSan's checks in Eigen's own templates cost a minute and a
# half of that build and test none of our code (the callers, in their own files, keep every
# check). ASan must stay: Eigen's aligned allocation differs with and without it (a matrix made in
# one file and freed in another would not match).
if(CMAKE_CXX_FLAGS MATCHES "-fsanitize=[^ ]*undefined")
  set_source_files_properties(src/detail/dense.cpp PROPERTIES COMPILE_OPTIONS "-fno-sanitize=undefined")
endif()

install(TARGETS loopsmith_runtime loopsmith_core EXPORT loopsmithTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/loopsmith DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
