// The definition of a C symbol that comes after this executable's in the dynamic linker's search:
// the system library's, for the stand-ins that define the same symbol here to sit in front of it
// (dynamic_cast_memo.cpp, small_lu.cpp). Missing, it aborts naming the symbol: a stand-in that
// cannot reach the real function has no answer to give.
#pragma once

#include <dlfcn.h>

#include <cstdio>
#include <cstdlib>

namespace cfn::physics::detail {

template <class F>
F next_definition(const char* what, const char* name) {
  void* f = dlsym(RTLD_NEXT, name);
  if (f == nullptr) {
    std::fprintf(stderr, "%s: the system's %s was not found (%s)\n", what, name, dlerror());
    std::abort();
  }
  return reinterpret_cast<F>(f);
}

}  // namespace cfn::physics::detail
