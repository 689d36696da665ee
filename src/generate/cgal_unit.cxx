// Anchor of the pm2d_cgal object library (CMakeLists.txt): keeps the library well-formed
// whatever the set of *_cgal.cpp files. Intentionally empty.
