# Header-only: what both algorithm libraries share.
colmap_ext_add_test(progress_test SOURCES progress_test.cc LINK "")
