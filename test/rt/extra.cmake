# rt tests beyond the glob (included from peic_test_area(rt unit ...)).
# The loops' allocation test counts with the shared interposed malloc family.
target_link_libraries(loop_alloc_test PRIVATE peic_alloc_counter)
