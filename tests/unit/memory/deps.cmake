# unit_memory edits store files below the library (an old schema) with SQLite itself.
target_link_libraries(unit_memory PRIVATE SQLite::SQLite3)
