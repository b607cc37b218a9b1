// A memo in front of the C++ runtime's __dynamic_cast, for the processes that run Simbody.
//
// Why: Debian's Simbody 3.7 is built without NDEBUG, and Simbody's SimTK_DYNAMIC_CAST_DEBUG
// (SimTKcommon/internal/common.h) is then dynamic_cast rather than static_cast. Every cache
// entry Simbody reads from a State (Value<T>::downcast) and every handle-to-implementation step
// (getImpl()) is a full dynamic_cast through its class hierarchies: about a fifth of the
// physics' time (docs/physics.md, "Speed"). The casts are always the same few dozen, so their
// answers are remembered.
//
// Why it is exact: the Itanium C++ ABI's __dynamic_cast(src, src_type, dst_type, src2dst) finds
// the whole object through the vtable that src points to (its offset-to-top and type), then
// searches the whole type's hierarchy; the answer is a subobject of that whole object, at a
// fixed distance from src. That distance (or "no such subobject") is a function of src's vtable
// pointer and the three other arguments: one vtable belongs to one (most-derived type, subobject)
// pair, and objects under construction point to other vtables (construction vtables, or their
// base's own). So the memo maps those four values to the distance. A vtable stays where it is
// while its library is loaded, and these processes never unload one.
//
// How: this definition, linked into the executable, comes before libstdc++'s in the dynamic
// linker's search, so Simbody's (and every other) call lands here; a miss asks libstdc++'s
// through dlsym(RTLD_NEXT). The memo is per thread (no locks), direct-mapped, 256 entries.
// Nothing about a flight changes: the same pointers come back, only sooner.
#include "host_sim/physics/next_definition.hpp"

#include <cxxabi.h>

#include <cstddef>
#include <cstdint>

namespace {

using DynamicCast = void* (*)(const void*, const abi::__class_type_info*, const abi::__class_type_info*,
                              std::ptrdiff_t);

DynamicCast runtime_dynamic_cast() {
  static const DynamicCast next =
      cfn::physics::detail::next_definition<DynamicCast>("dynamic_cast_memo", "__dynamic_cast");
  return next;
}

struct Entry {
  const void* vtable = nullptr;  // nullptr: empty (a polymorphic object's vtable pointer is never null)
  const void* src_type = nullptr;
  const void* dst_type = nullptr;
  std::ptrdiff_t src2dst = 0;
  std::ptrdiff_t offset = 0;  // result - src; kNotFound when there is no such subobject
};

// No subobject is this far from another in any object.
constexpr std::ptrdiff_t kNotFound = PTRDIFF_MIN;
constexpr std::size_t kEntries = 256;
thread_local Entry memo[kEntries];

// Simbody's implementation objects are heap-allocated and their vtables are 8-aligned; their
// type_info objects are 16 bytes apart at least.
inline std::size_t slot(const void* vtable, const void* dst_type) {
  const auto a = reinterpret_cast<std::uintptr_t>(vtable), b = reinterpret_cast<std::uintptr_t>(dst_type);
  return static_cast<std::size_t>(((a >> 3) ^ (a >> 11) ^ (b >> 4)) % kEntries);
}

// The miss path, out of line so the hit path needs no stack frame.
[[gnu::noinline]] void* ask_runtime(Entry& e, const void* vtable, const void* src_ptr,
                                    const abi::__class_type_info* src_type,
                                    const abi::__class_type_info* dst_type, std::ptrdiff_t src2dst) {
  void* result = runtime_dynamic_cast()(src_ptr, src_type, dst_type, src2dst);
  e.vtable = vtable;
  e.src_type = src_type;
  e.dst_type = dst_type;
  e.src2dst = src2dst;
  e.offset = result != nullptr ? static_cast<const char*>(result) - static_cast<const char*>(src_ptr) : kNotFound;
  return result;
}

}  // namespace

namespace __cxxabiv1 {

extern "C" void* __dynamic_cast(const void* src_ptr, const __class_type_info* src_type,
                                const __class_type_info* dst_type, std::ptrdiff_t src2dst) {
  if (src_ptr == nullptr) return nullptr;
  const void* vtable = *static_cast<const void* const*>(src_ptr);
  Entry& e = memo[slot(vtable, dst_type)];
  if (e.vtable == vtable && e.dst_type == dst_type && e.src_type == src_type && e.src2dst == src2dst) [[likely]]
    return e.offset == kNotFound ? nullptr : const_cast<char*>(static_cast<const char*>(src_ptr) + e.offset);
  return ask_runtime(e, vtable, src_ptr, src_type, dst_type, src2dst);
}

}  // namespace __cxxabiv1
