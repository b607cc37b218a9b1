// host_sim/physics/dynamic_cast_memo.cpp: the memo answers every dynamic_cast exactly as the C++
// runtime does, and it is the __dynamic_cast that the process (Simbody included) calls.
#include <gtest/gtest.h>

#include <cxxabi.h>
#include <dlfcn.h>

#include <cstddef>
#include <typeinfo>
#include <vector>

namespace {

using DynamicCast = void* (*)(const void*, const abi::__class_type_info*, const abi::__class_type_info*,
                              std::ptrdiff_t);

DynamicCast runtime_cast() { return reinterpret_cast<DynamicCast>(dlsym(RTLD_NEXT, "__dynamic_cast")); }

const abi::__class_type_info* info(const std::type_info& t) {
  return static_cast<const abi::__class_type_info*>(&t);
}

// A zoo of hierarchies: single chains, multiple bases (cross casts), a diamond through virtual
// bases, an ambiguous base and a private one.
struct Root { virtual ~Root() = default; int r = 0; };
struct Mid : Root { int m = 1; };
struct Leaf : Mid { int l = 2; };
struct Other { virtual ~Other() = default; int o = 3; };
struct Both : Leaf, Other { int b = 4; };
struct VLeft : virtual Root { int vl = 5; };
struct VRight : virtual Root { int vr = 6; };
struct Diamond : VLeft, VRight { int d = 7; };
struct Twice1 : Root {};
struct Twice2 : Root {};
struct Ambiguous : Twice1, Twice2 {};  // two Roots: a cast from Other finds no unique one
struct AmbiguousOther : Ambiguous, Other {};
struct Hidden : private Mid, public Other {  // Mid, and so Root, is a private base
  const Root* root() const { return this; }
};
struct Sealed : private Root {  // Root is private in Sealed, Sealed public in Opened
  const Root* root() const { return this; }
};
struct Opened : Sealed, Other {};

// What a cast gives, as an offset from the source (or "none"), so that answers for two objects
// compare.
struct Answer {
  bool found;
  std::ptrdiff_t offset;
  bool operator==(const Answer& o) const { return found == o.found && (!found || offset == o.offset); }
};
Answer answer(const void* src, const void* result) {
  return {result != nullptr, result ? static_cast<const char*>(result) - static_cast<const char*>(src) : 0};
}

struct Case {
  const void* src;
  const abi::__class_type_info* src_type;
  const abi::__class_type_info* dst_type;
  std::ptrdiff_t src2dst;
};

// Every case through the process's __dynamic_cast (the memo) twice, a miss then a hit, against
// the runtime's.
void expect_same_as_runtime(const std::vector<Case>& cases) {
  const DynamicCast runtime = runtime_cast();
  ASSERT_NE(runtime, nullptr);
  for (int pass = 0; pass < 3; ++pass) {
    for (std::size_t i = 0; i < cases.size(); ++i) {
      const Case& c = cases[i];
      const Answer want = answer(c.src, runtime(c.src, c.src_type, c.dst_type, c.src2dst));
      const Answer got = answer(c.src, abi::__dynamic_cast(c.src, c.src_type, c.dst_type, c.src2dst));
      EXPECT_TRUE(got == want) << "case " << i << " pass " << pass << ": " << c.src_type->name() << " -> "
                               << c.dst_type->name() << " found " << got.found << " offset " << got.offset
                               << ", the runtime: found " << want.found << " offset " << want.offset;
    }
  }
}

TEST(DynamicCastMemo, IsTheDynamicCastTheProcessCalls) {
  void* ours = dlsym(RTLD_DEFAULT, "__dynamic_cast");
  void* runtimes = dlsym(RTLD_NEXT, "__dynamic_cast");
  ASSERT_NE(ours, nullptr);
  ASSERT_NE(runtimes, nullptr);
  // The first definition in the global search order, which Simbody's and libstdc++'s own calls
  // bind to, is this executable's.
  EXPECT_NE(ours, runtimes);
  EXPECT_EQ(ours, reinterpret_cast<void*>(&abi::__dynamic_cast));
  Dl_info where{};
  ASSERT_NE(dladdr(ours, &where), 0);
  Dl_info self{};
  ASSERT_NE(dladdr(reinterpret_cast<void*>(&runtime_cast), &self), 0);
  EXPECT_EQ(where.dli_fbase, self.dli_fbase) << "__dynamic_cast comes from " << where.dli_fname;
}

TEST(DynamicCastMemo, AnswersAsTheRuntimeForEveryKindOfCast) {
  Both both1, both2;
  Diamond diamond1, diamond2;
  AmbiguousOther amb;
  Hidden hidden;
  Leaf leaf;
  Root root;
  std::vector<Case> cases;
  const auto add = [&](const void* src, const std::type_info& from, const std::type_info& to,
                       std::ptrdiff_t hint = -1) { cases.push_back({src, info(from), info(to), hint}); };
  for (Both* b : {&both1, &both2}) {  // two objects of one type: the same offsets, other addresses
    add(static_cast<Root*>(b), typeid(Root), typeid(Leaf));      // down a chain
    add(static_cast<Root*>(b), typeid(Root), typeid(Both));      // down to the whole object
    add(static_cast<Root*>(b), typeid(Root), typeid(Other));     // across
    add(static_cast<Other*>(b), typeid(Other), typeid(Root));    // across, from the second base
    add(static_cast<Other*>(b), typeid(Other), typeid(Both));    // down from the second base
    add(static_cast<Other*>(b), typeid(Other), typeid(Diamond)); // not there at all
  }
  for (Diamond* d : {&diamond1, &diamond2}) {  // through virtual bases
    add(static_cast<Root*>(d), typeid(Root), typeid(VLeft));
    add(static_cast<Root*>(d), typeid(Root), typeid(VRight));
    add(static_cast<Root*>(d), typeid(Root), typeid(Diamond));
    add(static_cast<VRight*>(d), typeid(VRight), typeid(VLeft));
  }
  add(static_cast<Other*>(&amb), typeid(Other), typeid(Root));      // ambiguous: none
  add(static_cast<Other*>(&amb), typeid(Other), typeid(Twice2));    // unique: found
  add(static_cast<Root*>(static_cast<Twice1*>(&amb)), typeid(Root), typeid(Other));
  add(hidden.root(), typeid(Root), typeid(Other));                  // from a private base: none
  add(static_cast<Other*>(&hidden), typeid(Other), typeid(Mid));    // to a private base: none
  add(static_cast<Root*>(&leaf), typeid(Root), typeid(Both));       // a Leaf is no Both
  add(&root, typeid(Root), typeid(Mid));
  add(static_cast<Root*>(&leaf), typeid(Root), typeid(Mid), 0);     // the compiler's hint for a public base at 0
  // One object and one target reached from two static types with the same vtable pointer (Root
  // and Sealed are Opened's primary bases): from the public Sealed the cast finds Other, from
  // the private Root it does not, so the memo must tell the two apart.
  Opened opened;
  add(static_cast<Sealed*>(&opened), typeid(Sealed), typeid(Other));
  add(static_cast<Sealed*>(&opened)->root(), typeid(Root), typeid(Other));
  expect_same_as_runtime(cases);
}

// Objects under construction point to their bases' vtables (or construction vtables): a cast in a
// base's constructor sees only the base, and the finished object's cast sees it all.
struct Probe : virtual Root {
  Probe() { during = dynamic_cast<Other*>(static_cast<Root*>(this)) != nullptr; }
  bool during = true;
};
struct Built : Probe, Other {};

TEST(DynamicCastMemo, ObjectsUnderConstructionAreCastAsTheirBases) {
  for (int i = 0; i < 3; ++i) {
    Built b;
    EXPECT_FALSE(b.during) << "in Probe's constructor the object is no Other yet";
    EXPECT_NE(dynamic_cast<Other*>(static_cast<Root*>(&b)), nullptr);
  }
}

// More casts than the memo has entries, so slots are shared and entries replaced.
template <int N>
struct Many : Root { int n = N; };

template <int... N>
void add_many(std::vector<Case>& cases, std::vector<Root*>& keep, std::integer_sequence<int, N...>) {
  (keep.push_back(new Many<N>()), ...);
  std::size_t i = keep.size() - sizeof...(N);
  ((cases.push_back({keep[i], info(typeid(Root)), info(typeid(Many<N>)), -1}),
    cases.push_back({keep[i], info(typeid(Root)), info(typeid(Many<(N + 1) % 300>)), -1}), ++i),
   ...);
}

TEST(DynamicCastMemo, StaysExactWhenCastsOutnumberItsEntries) {
  std::vector<Case> cases;
  std::vector<Root*> keep;
  add_many(cases, keep, std::make_integer_sequence<int, 300>{});
  expect_same_as_runtime(cases);
  for (Root* r : keep) delete r;
}

}  // namespace
