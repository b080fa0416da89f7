# The numbered examples, each a small script a new user can read and run; CTest runs them as
# smoke tests (each in its own scratch folder).
if(BUILD_TESTING)
  foreach(example 01-describe-a-flash-file 02-convert-and-render 03-uniform-against-adaptive
                  04-parallel-render)
    add_test(NAME example_${example}
      COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/${example}.sh ${PROJECT_BINARY_DIR}/bin
              ${CMAKE_CURRENT_BINARY_DIR}/${example})
    set_tests_properties(example_${example} PROPERTIES TIMEOUT 300)
    if(example MATCHES "parallel")
      set_tests_properties(example_${example} PROPERTIES RUN_SERIAL ON)
    endif()
  endforeach()
endif()
