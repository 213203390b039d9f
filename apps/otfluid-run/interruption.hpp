// SIGINT, SIGTERM and SIGHUP during a run, and SIGPIPE (stdout or stderr is a pipe whose reader went away):
// the handler only records which signal came, in the app's one global (an async-signal-safe
// std::sig_atomic_t); the run checks it between steps, finishes the step it is in, writes its final state and
// stops (status "interrupted", resumable). A second SIGINT, SIGTERM or SIGHUP, whichever came first, ends
// the process at once (the handler puts back their default actions on the first): what a kill -9 would
// leave, which `--resume` also continues from. After a SIGPIPE, later writes to the closed pipe fail
// quietly instead of ending the process.
#pragma once

#include <signal.h>

#include <iterator>
#include <string>

namespace otfluid_run {

// Installs the handlers for as long as it lives (the run's loop), and restores the previous ones.
class InterruptHandlers {
public:
    InterruptHandlers();
    ~InterruptHandlers();
    InterruptHandlers(const InterruptHandlers&) = delete;
    InterruptHandlers& operator=(const InterruptHandlers&) = delete;

    // 0 while no signal came, else the first that did: SIGINT, SIGTERM, SIGHUP or SIGPIPE.
    int received() const;

private:
    static constexpr int handled[] = {SIGINT, SIGTERM, SIGHUP};
    struct sigaction previous_[std::size(handled)] {};
};

// For the whole process (main): a write to a pipe whose reader went away records SIGPIPE, which stops a run
// like the signals above, instead of killing the process half-way through a step or its set-up.
void watch_broken_pipes();

// "SIGINT", "SIGTERM", "SIGHUP", "SIGPIPE".
std::string signal_name(int signal);

}  // namespace otfluid_run
