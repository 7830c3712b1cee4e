// Owns the precompiled header every test area reuses (tests/CMakeLists.txt); no code.
