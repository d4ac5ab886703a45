# The control tests also drive the in-process closed loop (peic_experiment_lib).
foreach(src ${srcs})
  get_filename_component(name ${src} NAME_WE)
  target_link_libraries(${name} PRIVATE peic_experiment_lib)
endforeach()
# laws_test counts the heap allocations of step() (compiled in the library) with the
# interposed malloc family.
target_link_libraries(laws_test PRIVATE peic_alloc_counter)
