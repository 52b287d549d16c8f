/* mwmr-fmi native FMI layer: the process library (mwmr_process.h): one mwmr_process_state per process. */
#include "mwmr_process.h"

static mwmr_process_state state_ = {MWMR_PROCESS_VERSION, PTHREAD_MUTEX_INITIALIZER, {0, 0, 0}, {0, 0, 0}};

__attribute__((visibility("default"))) mwmr_process_state *mwmr_process_state_v1(void);

mwmr_process_state *mwmr_process_state_v1(void) { return &state_; }
