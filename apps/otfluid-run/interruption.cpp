// The signal handlers of a run: sigaction with SA_RESETHAND (a second signal takes the default action,
// ending the process) and SA_RESTART (writes in progress are not cut short by the first).
#include "interruption.hpp"

#include <signal.h>

#include <csignal>
#include <cstring>

namespace otfluid_run {

namespace {

// The one global of the app: which signal came (0: none). Written only by the handler.
volatile std::sig_atomic_t received_signal = 0;

extern "C" void record_signal(int signal) { received_signal = signal; }

}  // namespace

InterruptHandlers::InterruptHandlers() {
    received_signal = 0;
    struct sigaction action;
    std::memset(&action, 0, sizeof action);
    action.sa_handler = record_signal;
    sigemptyset(&action.sa_mask);
    action.sa_flags = SA_RESETHAND | SA_RESTART;
    ::sigaction(SIGINT, &action, &previous_int_);
    ::sigaction(SIGTERM, &action, &previous_term_);
}

InterruptHandlers::~InterruptHandlers() {
    ::sigaction(SIGINT, &previous_int_, nullptr);
    ::sigaction(SIGTERM, &previous_term_, nullptr);
}

int InterruptHandlers::received() const { return received_signal; }

std::string signal_name(int signal) {
    switch (signal) {
        case SIGINT: return "SIGINT";
        case SIGTERM: return "SIGTERM";
        default: return "signal " + std::to_string(signal);
    }
}

}  // namespace otfluid_run
