// The signal handlers of a run: sigaction with SA_RESTART (writes in progress are not cut short by the
// signal); the first signal puts back the default action of SIGINT, SIGTERM and SIGHUP, so that a second one
// of any of them ends the process. SIGPIPE keeps its handler, which records only the first signal.
#include "interruption.hpp"

#include <signal.h>

#include <atomic>
#include <csignal>
#include <cstring>
#include <iterator>

namespace otfluid_run {

namespace {

// The one global of the app: which signal came first (0: none). Written only by the handler, with a
// compare-and-swap: lock-free, so async-signal-safe.
std::atomic<int> received_signal{0};
static_assert(std::atomic<int>::is_always_lock_free);

// Only async-signal-safe calls here: the compare-and-swap, sigaction and raise.
extern "C" void record_signal(int signal) {
    int none = 0;
    const bool first = received_signal.compare_exchange_strong(none, signal);
    struct sigaction action;
    std::memset(&action, 0, sizeof action);
    sigemptyset(&action.sa_mask);
    action.sa_handler = SIG_DFL;
    for (const int stop : {SIGINT, SIGTERM, SIGHUP}) ::sigaction(stop, &action, nullptr);
    // A second stop signal can reach this handler too: sent right after the first, it may be delivered to
    // another of the process's (OpenMP) threads while the first handler runs, before the default action is
    // back. It ends the process now, as one arriving later does.
    if (!first && signal != SIGPIPE) ::raise(signal);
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

int InterruptHandlers::received() const { return received_signal.load(); }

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
