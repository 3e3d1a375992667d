/* For the modules that call the program back (core/vp_module.h; fd_solver/vp_petsc_module.h,
 * io/vp_h5_module.h, segment/vp_segment_cv_module.h). Such a module NAME has two tables: the
 * program's functions it calls (vp_NAME_host: error_set and log, which cross as formatted text,
 * then HOST_FUNCS) and its own (vp_NAME_table: MODULE_FUNCS), handed over by its entry
 * NAME_v1(host). The module sees none of the program's symbols (they are hidden in the command
 * and in libvoxphantom.so alike), so its entry file defines each program function it calls as a
 * call through the host table, g_host: messages are formatted in the module, and the program's
 * error state and log are the ones its callers read. */
#ifndef VP_MODULE_HOST_H
#define VP_MODULE_HOST_H

#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>

#include "vp_error.h"
#include "vp_log.h"

/* Each table member is typed by the function's own declaration, so a changed signature is a
 * compile error on both sides. */
#define VP_MODULE_MEMBER(f) __typeof__(f) *f;
#define VP_MODULE_ITEM(f) f,

/* The types vp_NAME_host, vp_NAME_table and vp_NAME_entry. Each table starts with its size: a
 * module refuses the host table of another build (NAME_v1 returns NULL), and the other way. */
#define VP_MODULE_TABLES(name, HOST_FUNCS, MODULE_FUNCS)                                                               \
    typedef struct {                                                                                                   \
        size_t size;                                                                                                   \
        vp_status (*error_set)(vp_status code, const char *msg);                                                       \
        void (*log)(vp_log_level level, const char *msg);                                                              \
        HOST_FUNCS(VP_MODULE_MEMBER)                                                                                   \
    } vp_##name##_host;                                                                                                \
    typedef struct {                                                                                                   \
        size_t size;                                                                                                   \
        MODULE_FUNCS(VP_MODULE_MEMBER)                                                                                 \
    } vp_##name##_table;                                                                                               \
    typedef const vp_##name##_table *(*vp_##name##_entry)(const vp_##name##_host *host);

/* ---- in the program: the host table k_host ------------------------------------------------ */

#define VP_MODULE_HOST(name, HOST_FUNCS)                                                                               \
    static vp_status host_error(vp_status code, const char *msg) { return vp_error_set(code, "%s", msg); }            \
    static void host_log(vp_log_level level, const char *msg) { vp_log(level, "%s", msg); }                           \
    static const vp_##name##_host k_host = {sizeof(vp_##name##_host), host_error, host_log,                            \
                                            HOST_FUNCS(VP_MODULE_ITEM)};

/* ---- in the module's entry file ----------------------------------------------------------- */

/* printf-style fmt and its arguments into the char array buf */
#define VP_FORMAT(buf, fmt)                                                                                            \
    va_list ap;                                                                                                        \
    va_start(ap, fmt);                                                                                                 \
    vsnprintf(buf, sizeof buf, fmt, ap);                                                                               \
    va_end(ap)

/* g_host, vp_error_set and vp_log through it, and the entry NAME_v1 returning MODULE_FUNCS */
#define VP_MODULE_ENTRY(name, MODULE_FUNCS)                                                                            \
    static const vp_##name##_host *g_host;                                                                             \
    vp_status vp_error_set(vp_status code, const char *fmt, ...)                                                       \
    {                                                                                                                  \
        char msg[1024];                                                                                                \
        VP_FORMAT(msg, fmt);                                                                                           \
        return g_host->error_set(code, msg);                                                                           \
    }                                                                                                                  \
    void vp_log(vp_log_level level, const char *fmt, ...)                                                              \
    {                                                                                                                  \
        char msg[2048];                                                                                                \
        VP_FORMAT(msg, fmt);                                                                                           \
        g_host->log(level, msg);                                                                                       \
    }                                                                                                                  \
    static const vp_##name##_table k_table = {sizeof(vp_##name##_table), MODULE_FUNCS(VP_MODULE_ITEM)};                \
    VP_API const vp_##name##_table *name##_v1(const vp_##name##_host *host);                                           \
    const vp_##name##_table *name##_v1(const vp_##name##_host *host)                                                   \
    {                                                                                                                  \
        if (!host || host->size != sizeof *host) return NULL;                                                          \
        g_host = host;                                                                                                 \
        return &k_table;                                                                                               \
    }

/* f(params) { return the program's f(args); } */
#define VP_FORWARD(ret, f, params, args)                                                                               \
    ret f params { return g_host->f args; }
#define VP_FORWARD_VOID(f, params, args)                                                                               \
    void f params { g_host->f args; }

#endif
