// The signal handlers of a run: sigaction with SA_RESTART (writes in progress are not cut short by the
// signal); the first signal puts back the default action of SIGINT, SIGTERM and SIGHUP, so that a second one
// of any of them ends the process. SIGPIPE keeps its handler, which records only the first signal.
#include "interruption.hpp"

#include <signal.h>

#include <csignal>
#include <cstring>
#include <iterator>

namespace otfluid_run {

namespace {

// The one global of the app: which signal came first (0: none). Written only by the handler.
volatile std::sig_atomic_t received_signal = 0;

// Only async-signal-safe calls here: sigaction and the write of a sig_atomic_t.
extern "C" void record_signal(int signal) {
    if (received_signal == 0) received_signal = signal;
    struct sigaction action;
    std::memset(&action, 0, sizeof action);
    sigemptyset(&action.sa_mask);
    action.sa_handler = SIG_DFL;
    for (const int stop : {SIGINT, SIGTERM, SIGHUP}) ::sigaction(stop, &action, nullptr);
}

}  // namespace

InterruptHandlers::InterruptHandlers() {
    struct sigaction action;
    std::memset(&action, 0, sizeof action);
    action.sa_handler = record_signal;
    sigemptyset(&action.sa_mask);
    for (const int signal : handled) sigaddset(&action.sa_mask, signal);
    action.sa_flags = SA_RESTART;
    for (std::size_t k = 0; k < std::size(handled); ++k) ::sigaction(handled[k], &action, &previous_[k]);
}

InterruptHandlers::~InterruptHandlers() {
    for (std::size_t k = 0; k < std::size(handled); ++k) ::sigaction(handled[k], &previous_[k], nullptr);
}

int InterruptHandlers::received() const { return received_signal; }

void watch_broken_pipes() {
    struct sigaction action;
    std::memset(&action, 0, sizeof action);
    action.sa_handler = record_signal;
    sigemptyset(&action.sa_mask);
    action.sa_flags = SA_RESTART;
    ::sigaction(SIGPIPE, &action, nullptr);
}

std::string signal_name(int signal) {
    switch (signal) {
        case SIGINT: return "SIGINT";
        case SIGTERM: return "SIGTERM";
        case SIGHUP: return "SIGHUP";
        case SIGPIPE: return "SIGPIPE";
        default: return "signal " + std::to_string(signal);
    }
}

}  // namespace otfluid_run
