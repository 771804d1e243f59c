#pragma once
// CPU time that simulated devices spend inside a rover task's call (a
// SimCamera rendering the frame the task grabs, say). That work is the
// hardware's on the rover, not the task's, so the virtual executor takes it
// out of the task's measured execution time. Per thread: the rover's tasks and
// the sim backend share one thread (the cameras' own render threads are no
// task's time at all).

#include "hal/time.hpp"

namespace forager::hal {

// Measures the CPU time of its scope as simulated-device work.
class ScopedSimWork {
public:
    ScopedSimWork();
    ~ScopedSimWork();
    ScopedSimWork(const ScopedSimWork&) = delete;
    ScopedSimWork& operator=(const ScopedSimWork&) = delete;

private:
    Duration start_;
};

// The simulated-device CPU time of this thread since the last call, and reset.
Duration TakeSimWork();

}  // namespace forager::hal
