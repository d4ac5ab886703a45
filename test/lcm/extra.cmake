# The command-path allocation test counts with the shared interposed malloc family.
target_link_libraries(publish_alloc_test PRIVATE peic_alloc_counter)
