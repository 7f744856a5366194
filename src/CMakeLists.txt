# One library for every layer; the CLI is a thin program on top of it. The
# motion-data layer (with common) is an object library inside it, so that the
# fuzzers, which exercise only its readers, build only it.
add_library(chor_motion OBJECT
  common/errors.cpp
  common/utf8.cpp
  common/atomic_file.cpp
  common/npy.cpp
  common/safetensors.cpp
  motion/skeleton.cpp
  motion/bones.cpp
  motion/foot_plant.cpp
  motion/limb_reach.cpp
  motion/floor.cpp
  motion/pose.cpp
  motion/coordinates.cpp
  motion/clip.cpp
  motion/rotation.cpp
  motion/bvh.cpp
  motion/bvh_write.cpp
  motion/kinect_csv.cpp
  motion/retarget.cpp
  motion/joint_names.cpp
  motion/rig_reading.cpp
  motion/rig_structure.cpp
  motion/joint_conventions.cpp
  motion/couple_clip.cpp
  motion/resample.cpp
  motion/clip_store.cpp
  motion/corpus.cpp
  motion/corpus_import.cpp
  motion/import.cpp
  motion/couple_import.cpp
  motion/augment.cpp
)
target_include_directories(chor_motion PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(chor_motion PUBLIC fmt::fmt nlohmann_json::nlohmann_json)

add_library(chor_lib
  nn/lstm.cpp
  nn/lstm_kernels.cpp
  nn/lstm_kernels_bf16.cpp
  nn/gemm_bf16.cpp
  nn/packed_model.cpp
  nn/sampling.cpp
  nn/head.cpp
  nn/model.cpp
  nn/vae.cpp
  model/run_config.cpp
  model/vocabulary_file.cpp
  model/run_folder.cpp
  model/partner_encoding.cpp
  model/model.cpp
  train/optimizer.cpp
  train/windows.cpp
  train/partner_frames.cpp
  train/train_config.cpp
  train/run_folder.cpp
  train/validation.cpp
  train/starting_point.cpp
  train/training_input.cpp
  train/step.cpp
  train/trainer.cpp
  train/vocabulary_objective.cpp
  train/symbols.cpp
  train/dropout.cpp
  train/job.cpp
  train/collective.cpp
  train/gradient_reducer.cpp
  generate/generate.cpp
  generate/notation.cpp
  generate/compose.cpp
  generate/coupling.cpp
  generate/partner_contact.cpp
  generate/osc_receiver.cpp
  generate/frame_filters.cpp
  generate/settings.cpp
  generate/partner.cpp
  generate/session.cpp
  generate/session_manifest.cpp
  generate/osc_sender.cpp
  eval/metrics.cpp
  eval/classifier.cpp
  eval/grounding.cpp
  eval/couple.cpp
  eval/duet.cpp
  eval/vocabulary_eval.cpp
  eval/frechet.cpp
  eval/distribution.cpp
  eval/evaluate.cpp
  eval/methods.cpp
  eval/report_json.cpp
  eval/quality.cpp
  render/plot.cpp
  render/vocabulary_sheet.cpp
  render/figures.cpp
  render/quality_plot.cpp
  serve/exports.cpp
  serve/fields.cpp
  serve/generation.cpp
  serve/live.cpp
  serve/live_modes.cpp
  serve/live_panel.cpp
  serve/vocabulary_panel.cpp
  serve/jobs.cpp
  serve/partners.cpp
  serve/paths.cpp
  serve/routes.cpp
  serve/sessions.cpp
  serve/studio.cpp
  serve/views.cpp
  serve/server.cpp
  render/camera.cpp
  render/stick_figure.cpp
  render/scene.cpp
  render/video.cpp
  render/render.cpp
)
target_include_directories(chor_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(chor_lib PUBLIC chor_motion PkgConfig::BLAS PkgConfig::CAIRO PkgConfig::FONTCONFIG PkgConfig::HTTPLIB PkgConfig::LIBLO
                      OpenMP::OpenMP_CXX)
set_target_properties(chor_lib PROPERTIES OUTPUT_NAME chor)
if(CHOR_MPI)
  # Only this file calls MPI; collective.cpp reaches it when a launcher started chor.
  target_sources(chor_lib PRIVATE train/mpi_collective.cpp)
  set_source_files_properties(train/collective.cpp PROPERTIES COMPILE_DEFINITIONS CHOR_HAVE_MPI)
  target_link_libraries(chor_lib PUBLIC MPI::MPI_CXX)
endif()

add_executable(chor
  cli/main.cpp
  cli/cmd_import.cpp
  cli/cmd_info.cpp
  cli/cmd_train.cpp
  cli/cmd_bench.cpp
  cli/cmd_generate.cpp
  cli/cmd_session.cpp
  cli/motion_files.cpp
  cli/cmd_eval.cpp
  cli/cmd_studio.cpp
  cli/cmd_render.cpp
  cli/cmd_replay.cpp
  cli/cmd_live.cpp
  cli/cmd_vocab.cpp
  cli/summary.cpp
  cli/cmd_plot.cpp
)
target_link_libraries(chor PRIVATE chor_lib CLI11::CLI11)
# chor studio's defaults: the web front end and the shipped model in the source tree.
target_compile_definitions(chor PRIVATE CHOR_WEB_ASSETS="${CHOR_WEB_ASSETS}" CHOR_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
# build/chor: the path the README and scripts use.
set_target_properties(chor PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})

# import chor (src/python): the module _chor beside its package's Python files
# in build/python/chor, which PYTHONPATH=build/python (or the .pth file
# scripts/setup.sh writes) finds.
if(CHOR_PYTHON)
  pybind11_add_module(chor_python MODULE
    python/module.cpp
    python/arrays.cpp
    python/models.cpp
    python/files.cpp
  )
  target_link_libraries(chor_python PRIVATE chor_lib)
  set_target_properties(chor_python PROPERTIES OUTPUT_NAME _chor LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python/chor)
  file(GLOB CHOR_PYTHON_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/python/chor/*.py)
  foreach(py IN LISTS CHOR_PYTHON_FILES)
    get_filename_component(py_name ${py} NAME)
    configure_file(${py} ${CMAKE_BINARY_DIR}/python/chor/${py_name} COPYONLY)
  endforeach()
endif()
