#pragma once

// Whether this is the sanitizer build (ASan + UBSan run the planner ~5-10x
// slower, so tests widen their wall-clock limits there): GCC says so with
// __SANITIZE_ADDRESS__, clang only through __has_feature.
namespace climb::planner {
#if defined(__SANITIZE_ADDRESS__)
constexpr bool kSanitized = true;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
constexpr bool kSanitized = true;
#else
constexpr bool kSanitized = false;
#endif
#else
constexpr bool kSanitized = false;
#endif
}  // namespace climb::planner
