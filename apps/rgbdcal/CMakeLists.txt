# The command-line tool: one file per subcommand, each parses flags, calls one pipeline function and
# writes its outputs. commands.cc is the table of subcommands.
add_executable(rgbdcal
  main.cc
  board.cc
  commands.cc
  demo.cc
  detect.cc
  evaluate.cc
  export.cc
  fuse.cc
  handeye.cc
  inspect.cc
  report.cc
  simulate.cc
)
target_link_libraries(rgbdcal PRIVATE rgbdcal::pipeline rgbdcal::sim rgbdcal::depth rgbdcal::io rgbdcal::util CLI11::CLI11 rgbdcal_build_flags)
# detect.cc
target_link_libraries(rgbdcal PRIVATE rgbdcal::target)
# report.cc (and evaluate.cc, demo.cc)
target_link_libraries(rgbdcal PRIVATE rgbdcal::report)
