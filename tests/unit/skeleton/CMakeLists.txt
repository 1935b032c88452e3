toonstyle_add_test(toonstyle_skeleton_test
  SOURCES
    sequence_test.cc
    sequence_io_test.cc
    unify_test.cc
    feature_map_test.cc
    rig_clip_unify_test.cc
    bones_test.cc
    contacts_test.cc
  DEPS
    toonstyle::skeleton
    toonstyle::sample  # contacts on generated walks and jumps
    toonstyle::io)  # the real-data test reads a rig clip (core/io/rig_clip.h)
