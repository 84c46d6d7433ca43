/*
 * The FMI 2.0 logger handed to imported FMUs.
 *
 * fmi2CallbackLogger is C-variadic: the FMU passes a printf-style format and its
 * arguments. Stable Rust cannot define a variadic function, and a fixed-arity Rust
 * function standing in for one reads its arguments from the wrong place on ABIs that
 * pass variadic arguments differently (Apple arm64 puts them on the stack). So the
 * variadic function is defined here, in C: it formats the message with vsnprintf and
 * hands the finished text to a fixed-arity callback the importer supplies through the
 * component environment.
 */
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>

/* The first (and, for C, only visible) field of the component environment: where the
 * formatted message goes. `truncated` is non-zero when the message was cut to fit
 * SPINDLE_FMI_LOG_MAX bytes. */
typedef struct spindle_fmi_log_env spindle_fmi_log_env;
struct spindle_fmi_log_env {
    void (*deliver)(const spindle_fmi_log_env *env, const char *instance, int status,
                    const char *category, const char *message, int truncated);
};

/* Longest message delivered, terminating NUL included; a longer one is cut. */
#define SPINDLE_FMI_LOG_MAX 65536
/* Messages up to this size are formatted without a heap allocation. */
#define SPINDLE_FMI_LOG_STACK 1024

size_t spindle_fmi_log_max(void) { return SPINDLE_FMI_LOG_MAX; }

void spindle_fmi2_logger(void *component_environment, const char *instance, int status,
                         const char *category, const char *message, ...) {
    const spindle_fmi_log_env *env = (const spindle_fmi_log_env *)component_environment;
    if (env == NULL || env->deliver == NULL) {
        return;
    }
    if (message == NULL) {
        env->deliver(env, instance, status, category, NULL, 0);
        return;
    }
    char small[SPINDLE_FMI_LOG_STACK];
    va_list args;
    va_start(args, message);
    va_list again;
    va_copy(again, args);
    int needed = vsnprintf(small, sizeof small, message, args);
    va_end(args);
    if (needed < 0) {
        va_end(again);
        env->deliver(env, instance, status, category,
                     "(the FMU logged a message that cannot be formatted)", 0);
        return;
    }
    if ((size_t)needed < sizeof small) {
        va_end(again);
        env->deliver(env, instance, status, category, small, 0);
        return;
    }
    /* Too long for the stack buffer: format again into one of the needed size, at most
     * SPINDLE_FMI_LOG_MAX bytes. */
    size_t cap = (size_t)needed + 1;
    int truncated = 0;
    if (cap > SPINDLE_FMI_LOG_MAX) {
        cap = SPINDLE_FMI_LOG_MAX;
        truncated = 1;
    }
    char *big = (char *)malloc(cap);
    if (big == NULL) {
        va_end(again);
        /* vsnprintf always NUL-terminates: `small` holds the message's beginning. */
        env->deliver(env, instance, status, category, small, 1);
        return;
    }
    vsnprintf(big, cap, message, again);
    va_end(again);
    env->deliver(env, instance, status, category, big, truncated);
    free(big);
}
