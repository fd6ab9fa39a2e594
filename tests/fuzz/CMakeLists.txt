# The MCAP reader's fuzz corpus, replayed on every test run (deploy/fuzz.sh mcap grows it).
add_executable(mcap_corpus_test mcap_corpus_test.cc mcap_reader_fuzz.cc)
target_link_libraries(mcap_corpus_test PRIVATE stewart_mcap)
stewart_set_warnings(mcap_corpus_test)
add_test(NAME mcap_fuzz_corpus
         COMMAND mcap_corpus_test ${CMAKE_CURRENT_SOURCE_DIR}/corpus/mcap)

# The drive protocol's fuzz corpus (deploy/fuzz.sh drive grows it), replayed the same way.
add_executable(drive_protocol_corpus_test mcap_corpus_test.cc drive_protocol_fuzz.cc)
target_link_libraries(drive_protocol_corpus_test PRIVATE stewart_drive)
stewart_set_warnings(drive_protocol_corpus_test)
add_test(NAME drive_protocol_fuzz_corpus
         COMMAND drive_protocol_corpus_test ${CMAKE_CURRENT_SOURCE_DIR}/corpus/drive_protocol)
