# The documentation link check: relative links in README.md, CONTRIBUTING.md and docs/ resolve,
# docs/*.md paths named in source comments exist, and no file refers outside the repository.
add_test(NAME docs_links COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_links.py ${PROJECT_SOURCE_DIR})
set_tests_properties(docs_links PROPERTIES LABELS docs)
