# report/: the HTML report and the standard exports. Its scripts and styles are files here,
# compiled in by embed_asset.cmake (one generated source per file).
set(report_assets report.css errors.js charts.js viewer.js report.js)
set(report_asset_sources)
foreach(asset ${report_assets})
  string(MAKE_C_IDENTIFIER "${asset}" symbol)
  set(output ${CMAKE_CURRENT_BINARY_DIR}/asset_${symbol}.cc)
  add_custom_command(
    OUTPUT ${output}
    COMMAND ${CMAKE_COMMAND} -DINPUT=${CMAKE_CURRENT_SOURCE_DIR}/${asset} -DOUTPUT=${output}
            -DSYMBOL=${symbol} -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_asset.cmake
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${asset} ${CMAKE_CURRENT_SOURCE_DIR}/embed_asset.cmake
    COMMENT "Embedding report asset ${asset}"
    VERBATIM)
  list(APPEND report_asset_sources ${output})
endforeach()

rgbdcal_add_library(report
  SOURCES
    assets.cc
    exports.cc
    report.cc
    ${report_asset_sources}
  DEPS
    rgbdcal::io
    rgbdcal::eval
    rgbdcal::geometry
    rgbdcal::util
    nlohmann_json::nlohmann_json
  PRIVATE_DEPS
    rgbdcal_yaml
)

rgbdcal_add_test(report report_test SOURCES report_test.cc DEPS rgbdcal::report)
rgbdcal_add_test(report exports_test SOURCES exports_test.cc
                 DEPS rgbdcal::report rgbdcal_opencv_core)
