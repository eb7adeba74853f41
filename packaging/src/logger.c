/* The fmi2CallbackLogger handed to the FMUs that packaging probes.
 *
 * FMUs call it printf-style (FMI 2.0 section 2.1.5), e.g. with "%s" and the
 * message, so it has to be variadic; Rust cannot define one on stable. It
 * formats the message and prints one line to stderr. */
#include <stdarg.h>
#include <stdio.h>

static const char *status_name(int status) {
    static const char *names[] = {"OK", "Warning", "Discard", "Error", "Fatal", "Pending"};
    return status >= 0 && status < 6 ? names[status] : "?";
}

void packaging_logger(void *env, const char *instance, int status, const char *category,
                      const char *message, ...) {
    char text[4096];
    va_list args;
    (void)env;
    va_start(args, message);
    vsnprintf(text, sizeof text, message ? message : "(null)", args);
    va_end(args);
    fprintf(stderr, "    [%s] fmi2%s %s: %s\n", instance ? instance : "?", status_name(status),
            category ? category : "", text);
}

/* The logger of the wrong-GUID probe, whose refusal is expected: it prints
 * nothing and counts the messages in the int that env points to. */
void packaging_logger_count(void *env, const char *instance, int status, const char *category,
                            const char *message, ...) {
    (void)instance;
    (void)status;
    (void)category;
    (void)message;
    if (env) {
        ++*(int *)env;
    }
}
