# MQRBF_SANITIZE=ON builds everything with AddressSanitizer and UndefinedBehaviorSanitizer
# (the `debug` preset). UBSan is made fatal so that a report fails the test that caused it.
option(MQRBF_SANITIZE "Build with ASan and UBSan" OFF)
if(MQRBF_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
