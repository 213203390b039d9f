# What otfluid::io (scenes, CSV, state dumps, pictures, initial-velocity expressions) needs on top of
# otfluid::core; see
# otfluidCoreDependencies.cmake for how the build and the package config share this list.
otfluid_find_dependency(PNG)
otfluid_find_dependency(GIF)
otfluid_find_dependency(tomlplusplus 3)
otfluid_find_dependency(muparser 2.3 CONFIG)
