# The command-line tool: one file per subcommand, each parses flags, calls one pipeline function and
# writes its outputs. commands.cc is the table of subcommands.
add_executable(rgbdcal
  main.cc
  commands.cc
)
target_link_libraries(rgbdcal PRIVATE rgbdcal::util CLI11::CLI11 rgbdcal_build_flags)
