#pragma once
/// @file
/// Marker for functions on the 200 Hz cyclic path.
///
/// A function marked `VELEST_RT` must be `noexcept`, must not allocate, lock,
/// log, throw or loop without a compile-time bound. The marker is checked:
/// - `.ci/check-realtime.sh` fails when a `VELEST_RT` declaration is not `noexcept`;
/// - tests run marked functions under `velest::platform::AllocationCounter`
///   (alloc_counter.hpp) and assert zero allocations.
/// Under clang it also becomes an annotation that static analysers can read.

#if defined(__clang__)
#define VELEST_RT [[clang::annotate("velest::realtime")]]
#else
#define VELEST_RT
#endif
