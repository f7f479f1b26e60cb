/* Receives the variadic fmi2CallbackLogger and forwards the formatted message to Rust. */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>

typedef void (*naodrl_fmi2_forward)(void *ctx, const char *instance, int status,
                                    const char *category, const char *message);

/* The component environment our importer hands to the FMU. */
typedef struct {
    naodrl_fmi2_forward forward;
    void *ctx;
} naodrl_fmi2_log_env;

void naodrl_fmi2_logger(void *env, const char *instance, int status, const char *category,
                        const char *format, ...) {
    naodrl_fmi2_log_env *e = (naodrl_fmi2_log_env *)env;
    char small[512];
    va_list args;
    int n;
    if (e == NULL || e->forward == NULL) return;
    if (format == NULL) format = "";
    va_start(args, format);
    n = vsnprintf(small, sizeof small, format, args);
    va_end(args);
    if (n < 0) {
        e->forward(e->ctx, instance, status, category, "(message could not be formatted)");
    } else if ((size_t)n < sizeof small) {
        e->forward(e->ctx, instance, status, category, small);
    } else {
        char *big = (char *)malloc((size_t)n + 1);
        if (big == NULL) {
            e->forward(e->ctx, instance, status, category, small);
            return;
        }
        va_start(args, format);
        vsnprintf(big, (size_t)n + 1, format, args);
        va_end(args);
        e->forward(e->ctx, instance, status, category, big);
        free(big);
    }
}
