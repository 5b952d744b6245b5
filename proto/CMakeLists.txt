# vigil_proto: the generated gRPC/Protobuf code, in one library so it is
# generated and compiled once (it is the slowest part of a build).
add_library(vigil_proto STATIC vigil/v1/vigil.proto)
target_link_libraries(vigil_proto PUBLIC protobuf::libprotobuf gRPC::grpc++)
target_include_directories(vigil_proto PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
# A sanitized build compiles it with the main build's flags: not ours, not
# instrumented, and so answered by ccache (tests/sanitizers/sanitizers.cmake).
if(VIGIL_SANITIZE)
  set_property(TARGET vigil_proto PROPERTY COMPILE_OPTIONS ${VIGIL_PLAIN_COMPILE_OPTIONS})
endif()
# Generated code is not ours to warn about.
target_compile_options(vigil_proto PRIVATE -w)
protobuf_generate(TARGET vigil_proto LANGUAGE cpp IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR})
protobuf_generate(TARGET vigil_proto LANGUAGE grpc
  GENERATE_EXTENSIONS .grpc.pb.h .grpc.pb.cc
  PLUGIN "protoc-gen-grpc=$<TARGET_FILE:gRPC::grpc_cpp_plugin>"
  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR})

# What vigild, vigil-worker and vigil share about the API beyond its stubs:
# token and TLS handling, the JSON form of its messages, telemetry frames
# and trial results as messages.
add_library(vigil_rpc STATIC rpc_credentials.cc api_json.cc telemetry_proto.cc trial_result_proto.cc)
target_link_libraries(vigil_rpc PUBLIC vigil_core vigil_proto gRPC::grpc++ nlohmann_json::nlohmann_json)
target_include_directories(vigil_rpc PUBLIC ${CMAKE_SOURCE_DIR})
