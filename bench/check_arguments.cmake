# A benchmark's command line, as a test (bench_arguments.h): --help prints the usage line and
# exits 0 before any work; an unknown argument prints one error line and exits 2.
#   cmake -DBENCH=PATH -P check_arguments.cmake
execute_process(COMMAND "${BENCH}" --help RESULT_VARIABLE rc OUTPUT_VARIABLE out
                ERROR_VARIABLE err TIMEOUT 10)
if(NOT rc EQUAL 0 OR NOT out MATCHES "^usage: bench_[a-z_]+ " OR NOT err STREQUAL "")
    message(FATAL_ERROR "${BENCH} --help: exit ${rc}, stdout '${out}', stderr '${err}'")
endif()
execute_process(COMMAND "${BENCH}" --no-such-option RESULT_VARIABLE rc OUTPUT_VARIABLE out
                ERROR_VARIABLE err TIMEOUT 10)
string(REGEX MATCHALL "\n" newlines "${err}")
list(LENGTH newlines lines)
if(NOT rc EQUAL 2 OR NOT out STREQUAL "" OR NOT lines EQUAL 1
   OR NOT err MATCHES "unknown argument '--no-such-option'")
    message(FATAL_ERROR "${BENCH} --no-such-option: exit ${rc}, stdout '${out}', stderr '${err}'")
endif()
