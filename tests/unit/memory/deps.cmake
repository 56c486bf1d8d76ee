# unit_memory edits store files below the library (an old schema) with SQLite itself.
target_link_libraries(unit_memory PRIVATE SQLite::SQLite3)
# ... and reads and edits PostgreSQL memories with libpq itself (another program's view).
target_link_libraries(unit_memory PRIVATE PostgreSQL::PostgreSQL)
