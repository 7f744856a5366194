find_package(GTest REQUIRED)
include(GoogleTest)

# Each layer's tests sit in a folder named after it.
file(GLOB CHOR_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*/*.cpp)
add_executable(chor_tests ${CHOR_TEST_SOURCES})
target_link_libraries(chor_tests PRIVATE chor_lib GTest::gtest GTest::gtest_main)
target_include_directories(chor_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
if(CHOR_SANITIZE)
  # UBSan checks the library's code, which the tests run; the tests' own code
  # gets AddressSanitizer only (a quarter less of the sanitized build's time).
  target_compile_options(chor_tests PRIVATE -fno-sanitize=undefined)
endif()
target_compile_definitions(chor_tests PRIVATE
  CHOR_SHARED_DATA="${CHOR_SHARED_DATA}"
  CHOR_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
  CHOR_BINARY="$<TARGET_FILE:chor>"
  CHOR_TEST_CACHE="${CMAKE_BINARY_DIR}/test-cache")
add_dependencies(chor_tests chor)
# Whole data-parallel jobs under mpirun, on loopback.
if(CHOR_MPI AND MPIEXEC_EXECUTABLE)
  target_compile_definitions(chor_tests PRIVATE CHOR_MPIEXEC="${MPIEXEC_EXECUTABLE}")
endif()
gtest_discover_tests(chor_tests DISCOVERY_TIMEOUT 60)

# The house's size limits: no function in src/ over 80 lines, no file over 600
# (universal-ctags measures the functions; scripts/setup.sh installs it).
add_test(NAME Sizes.NoFunctionOver80LinesNoSourceFileOver600
         COMMAND bash ${CMAKE_SOURCE_DIR}/scripts/check_sizes.sh ${CMAKE_SOURCE_DIR}/src)

# The house's layers: each src/ folder includes only the layers below it
# (inference never the training layer), and the check itself refuses a tree that breaks it.
add_test(NAME Layers.EachLayerIncludesOnlyTheLayersBelowIt
         COMMAND bash ${CMAKE_SOURCE_DIR}/scripts/check_layers.sh ${CMAKE_SOURCE_DIR}/src)
add_test(NAME Layers.TheCheckRefusesInferenceReadingTraining
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/layers/check_layers_refuses.sh ${CMAKE_SOURCE_DIR}/scripts/check_layers.sh)

# Python users load corpora with numpy alone: check it with Debian's python3-numpy.
find_program(CHOR_SYSTEM_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(CHOR_SYSTEM_PYTHON)
  add_test(NAME Python.CorpusLoadsWithNumpy
           COMMAND ${CHOR_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/python/check_corpus_numpy.py
                   $<TARGET_FILE:chor> ${CHOR_SHARED_DATA} ${CMAKE_CURRENT_BINARY_DIR})
endif()

# import chor (src/python), under pytest with Debian's python3, the one it is built for.
if(CHOR_PYTHON)
  foreach(suite IN ITEMS module parity)
    if(suite STREQUAL "module")
      set(name Python.ModuleReadsWritesAndRefuses)
    else()
      set(name Python.ModuleDancesWhatChorGenerateWrites)
    endif()
    add_test(NAME ${name}
             COMMAND ${CHOR_PYTHON_EXECUTABLE} -m pytest -q -p no:cacheprovider
                     ${CMAKE_CURRENT_SOURCE_DIR}/python/test_${suite}.py)
    set_tests_properties(${name} PROPERTIES TIMEOUT 600 ENVIRONMENT
      "PYTHONPATH=${CMAKE_BINARY_DIR}/python;CHOR_BINARY=$<TARGET_FILE:chor>;CHOR_SHARED_DATA=${CHOR_SHARED_DATA};CHOR_SOURCE_DIR=${CMAKE_SOURCE_DIR}")
  endforeach()
  # The Blender add-on (blender/chor_addon), headless in Debian's Blender: skipped,
  # and said so, without Blender; CI sets CHOR_REQUIRE_BLENDER=1, which fails it instead.
  add_test(NAME Blender.AddonDancesABvhArmatureAsChorGenerateDoes
           COMMAND ${CHOR_PYTHON_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/blender/check_addon.py ${CMAKE_SOURCE_DIR}
                   ${CMAKE_BINARY_DIR} ${CHOR_SHARED_DATA} ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(Blender.AddonDancesABvhArmatureAsChorGenerateDoes PROPERTIES TIMEOUT 600 SKIP_RETURN_CODE 77)
  # Its panel in Blender's UI under Xvfb: the guide's screenshot.
  add_test(NAME Blender.AddonPanelScreenshot
           COMMAND ${CHOR_PYTHON_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/blender/check_panel_screenshot.py
                   ${CMAKE_SOURCE_DIR} ${CHOR_SHARED_DATA} ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(Blender.AddonPanelScreenshot PROPERTIES TIMEOUT 600 SKIP_RETURN_CODE 77)
endif()

# The studio in a real browser: Debian's chromium (CI installs it) driven by
# playwright-core, the front end's dev dependency (npm ci --prefix web).
# browser/run.sh skips it, naming what is missing, without chromium, node or
# playwright-core (scripts/setup.sh installs no chromium); CI sets
# CHOR_REQUIRE_CHROMIUM=1, which fails it instead.
add_test(NAME Browser.StudioDrawsAFigureAndShowsNewVariations
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/browser/run.sh $<TARGET_FILE:chor>
                 ${CMAKE_SOURCE_DIR}/models/cmu-dance ${CHOR_SHARED_DATA}/cmu-dance/indian ${CMAKE_SOURCE_DIR}/web
                 ${CHOR_SHARED_DATA}/cmu-dance/salsa)
set_tests_properties(Browser.StudioDrawsAFigureAndShowsNewVariations PROPERTIES TIMEOUT 900 SKIP_RETURN_CODE 77)

# Every shell block of the README and the user guide, run as printed on tiny
# sizes, its outcome checked (tests/docs/run_docs.py; docs/guide/README.md,
# "How these pages are tested"). One test a page, label docs; a page without a
# shell block has none. ARCHITECTURE.md is not a page of the guide (its
# untagged blocks are diagrams).
if(CHOR_SYSTEM_PYTHON)
  file(GLOB_RECURSE CHOR_DOC_PAGES CONFIGURE_DEPENDS RELATIVE ${CMAKE_SOURCE_DIR} ${CMAKE_SOURCE_DIR}/docs/*.md)
  list(PREPEND CHOR_DOC_PAGES README.md)
  list(REMOVE_ITEM CHOR_DOC_PAGES docs/ARCHITECTURE.md)
  get_filename_component(CHOR_SHARED_FOLDER ${CHOR_SHARED_DATA} DIRECTORY)
  foreach(page IN LISTS CHOR_DOC_PAGES)
    file(STRINGS ${CMAKE_SOURCE_DIR}/${page} fences REGEX "^```")
    set(opening TRUE)
    set(has_shell FALSE)
    foreach(fence IN LISTS fences)  # openings and closings alternate
      if(opening AND fence MATCHES "^```(sh|bash|shell)?[ \t]*$")
        set(has_shell TRUE)
      endif()
      if(opening)
        set(opening FALSE)
      else()
        set(opening TRUE)
      endif()
    endforeach()
    if(NOT has_shell)
      continue()
    endif()
    string(REGEX REPLACE "^docs/" "" name ${page})
    string(REGEX REPLACE "[.]md$" "" name ${name})
    string(REPLACE "/" "." name ${name})
    add_test(NAME Docs.${name}
             COMMAND ${CHOR_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/docs/run_docs.py --source ${CMAKE_SOURCE_DIR}
                     --build ${CMAKE_BINARY_DIR} --shared ${CHOR_SHARED_FOLDER} ${page})
    set_tests_properties(Docs.${name} PROPERTIES LABELS docs TIMEOUT 900)
  endforeach()
  # The runner itself: a failing block, or one whose outcome is not its annotation's, fails the page.
  add_test(NAME Docs.RunnerFailsABlockThatFailsOrMissesItsOutcome
           COMMAND ${CHOR_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/docs/test_runner.py ${CMAKE_SOURCE_DIR}
                   ${CMAKE_BINARY_DIR} ${CHOR_SHARED_FOLDER})
  set_tests_properties(Docs.RunnerFailsABlockThatFailsOrMissesItsOutcome PROPERTIES LABELS docs)
endif()
