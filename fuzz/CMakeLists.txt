# libFuzzer targets, one per reader of untrusted bytes: the file readers (on
# the motion layer alone), the studio's request handling and chor live's OSC input (on the library). Configure a separate
# build with clang: cmake -B build-fuzz -DCMAKE_CXX_COMPILER=clang++ -DCHOR_FUZZ=ON -DCHOR_TESTS=OFF
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "CHOR_FUZZ needs clang (-DCMAKE_CXX_COMPILER=clang++)")
endif()
foreach(target fuzz_bvh fuzz_kinect_csv fuzz_npy fuzz_safetensors)
  add_executable(${target} ${target}.cpp)
  target_link_libraries(${target} PRIVATE chor_motion)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer,address,undefined)
endforeach()
foreach(target fuzz_studio fuzz_osc)
  add_executable(${target} ${target}.cpp)
  target_link_libraries(${target} PRIVATE chor_lib)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer,address,undefined)
endforeach()
