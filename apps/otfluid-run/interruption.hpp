// SIGINT and SIGTERM during a run: the handler only records which signal came, in the app's one global (an
// async-signal-safe std::sig_atomic_t); the run checks it between steps, finishes the step it is in,
// writes its final state and stops. A second signal ends the process at once (the handler is reset on the
// first): what a kill -9 would leave, which `--resume` also continues from.
#pragma once

#include <signal.h>

#include <string>

namespace otfluid_run {

// Installs the handlers for as long as it lives (the run's loop), and restores the previous ones.
class InterruptHandlers {
public:
    InterruptHandlers();
    ~InterruptHandlers();
    InterruptHandlers(const InterruptHandlers&) = delete;
    InterruptHandlers& operator=(const InterruptHandlers&) = delete;

    // 0 while no signal came, else SIGINT or SIGTERM.
    int received() const;

private:
    struct sigaction previous_int_ {};
    struct sigaction previous_term_ {};
};

// "SIGINT", "SIGTERM".
std::string signal_name(int signal);

}  // namespace otfluid_run
