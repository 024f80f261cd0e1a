# cmake -DINPUT=<file> -DOUTPUT=<file.cc> -DSYMBOL=<name> -P embed_asset.cmake
# Writes the bytes of INPUT as a NUL-terminated char array (hex initialisers: no limit on string
# literal length, any content).
file(READ "${INPUT}" hex HEX)
string(LENGTH "${hex}" hex_length)
math(EXPR size "${hex_length} / 2")
string(REGEX REPLACE "([0-9a-f][0-9a-f])" "'\\\\x\\1'," bytes "${hex}")
# Line breaks every 32 bytes keep the generated file readable by editors.
string(REGEX REPLACE "(('[^']*',){32})" "\\1\n" bytes "${bytes}")
file(WRITE "${OUTPUT}.tmp"
  "// Generated from ${INPUT} by embed_asset.cmake; do not edit.\n"
  "#include <cstddef>\n"
  "namespace rgbdcal::report_assets {\n"
  "extern const char ${SYMBOL}[];\n"
  "extern const std::size_t ${SYMBOL}_size;\n"
  "const char ${SYMBOL}[] = {\n${bytes}'\\0'};\n"
  "const std::size_t ${SYMBOL}_size = ${size};\n"
  "}  // namespace rgbdcal::report_assets\n")
file(RENAME "${OUTPUT}.tmp" "${OUTPUT}")
