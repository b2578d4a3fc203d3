// LD_PRELOAD stub for the valgrind leak test only. libhwy (loaded through
// OpenImageIO -> libjxl) calls TimerResolution() from a static initialiser,
// which executes RDTSCP; valgrind 3.19 refuses RDTSCP when the CPU does not
// advertise it (as on this project's virtual machines) and kills the process
// with SIGILL. Nothing here uses hwy's timers, so a constant is enough.
#include <cstdint>

namespace hwy {
namespace platform {
uint64_t TimerResolution() { return 1; }
}  // namespace platform
}  // namespace hwy
