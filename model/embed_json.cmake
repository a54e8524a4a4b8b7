# Writes a C++ source defining rampart::model::kDefaultScenarioJson from a JSON file.
# Usage: cmake -DINPUT=file.json -DOUTPUT=out.cc -P embed_json.cmake
file(READ "${INPUT}" content)
string(FIND "${content}" ")rampart_json\"" bad)
if(NOT bad EQUAL -1)
  message(FATAL_ERROR "${INPUT} contains the raw-string delimiter")
endif()
file(WRITE "${OUTPUT}.tmp"
  "// Generated from ${INPUT} by model/embed_json.cmake. Do not edit.\n"
  "namespace rampart::model {\n"
  "extern const char* const kDefaultScenarioJson;\n"
  "const char* const kDefaultScenarioJson = R\"rampart_json(${content})rampart_json\";\n"
  "}  // namespace rampart::model\n")
file(COPY_FILE "${OUTPUT}.tmp" "${OUTPUT}" ONLY_IF_DIFFERENT)
file(REMOVE "${OUTPUT}.tmp")
