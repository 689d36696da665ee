# Run at every build (cmake -P, from the pm2d_build_info target): writes OUT from the template
# IN with the checkout's revision. configure_file leaves OUT untouched when the revision is
# unchanged, so an unchanged checkout rebuilds nothing.
execute_process(COMMAND git -C "${SRC}" describe --always --dirty --abbrev=12
                OUTPUT_VARIABLE PM2D_COMMIT RESULT_VARIABLE rc
                OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(NOT rc EQUAL 0 OR PM2D_COMMIT STREQUAL "")
  set(PM2D_COMMIT unknown)
endif()
configure_file("${IN}" "${OUT}" @ONLY)
