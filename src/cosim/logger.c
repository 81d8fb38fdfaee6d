/* The master's FMI 2.0 logger. Defining a C-variadic function needs unstable Rust, so this shim
 * receives the printf-style call, formats it with vsnprintf and forwards the finished text to a
 * Rust `extern "C"` sink. The sink's address heads the componentEnvironment the master passes to
 * fmi2Instantiate (struct below), so no symbol has to be resolved across the Rust/C link. */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>

typedef void (*hssv_cosim_sink)(void *env, const char *instance_name, int status,
                                const char *category, const char *message);

/* Layout of the head of the Rust `LogEnv` (#[repr(C)], first field the sink). */
typedef struct {
    hssv_cosim_sink sink;
} hssv_cosim_env;

void hssv_cosim_logger(void *env, const char *instance_name, int status, const char *category,
                       const char *format, ...) {
    char small[1024];
    char *text = small;
    char *heap = NULL;
    va_list args, again;
    int needed;

    va_start(args, format);
    va_copy(again, args);
    needed = vsnprintf(small, sizeof small, format ? format : "(null message)", args);
    va_end(args);
    if (needed < 0) {
        text = "(logger: the FMU sent a message that vsnprintf could not format)";
    } else if ((size_t)needed >= sizeof small) {
        heap = malloc((size_t)needed + 1);
        if (heap != NULL) {
            vsnprintf(heap, (size_t)needed + 1, format, again);
            text = heap;
        } /* else: keep the truncated text in `small` */
    }
    va_end(again);

    if (env != NULL && ((hssv_cosim_env *)env)->sink != NULL) {
        ((hssv_cosim_env *)env)->sink(env, instance_name, status, category, text);
    } else {
        /* An FMU that does not hand back componentEnvironment: still show the message. */
        fprintf(stderr, "[%s] %s: %s\n", instance_name ? instance_name : "?",
                category ? category : "", text);
    }
    free(heap);
}

void *hssv_cosim_calloc(size_t nobj, size_t size) { return calloc(nobj, size); }

void hssv_cosim_free(void *obj) { free(obj); }
