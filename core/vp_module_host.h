/* For the modules that call the program back (core/vp_module.h; fd_solver/vp_petsc_module.h,
 * io/vp_h5_module.h): the module sees none of the program's symbols (they are hidden in the
 * command and in libvoxphantom.so alike), so its entry file defines each program function it
 * calls as a call through the table the program handed it, g_host. Messages are formatted in
 * the module and cross as text: the program's error state and log are the ones its callers read. */
#ifndef VP_MODULE_HOST_H
#define VP_MODULE_HOST_H

#include <stdarg.h>
#include <stdio.h>

/* printf-style fmt and its arguments into the char array buf */
#define VP_FORMAT(buf, fmt)                                                                                            \
    va_list ap;                                                                                                        \
    va_start(ap, fmt);                                                                                                 \
    vsnprintf(buf, sizeof buf, fmt, ap);                                                                               \
    va_end(ap)

/* vp_error_set through g_host->error_set */
#define VP_HOST_ERROR_SET                                                                                              \
    vp_status vp_error_set(vp_status code, const char *fmt, ...)                                                       \
    {                                                                                                                  \
        char msg[1024];                                                                                                \
        VP_FORMAT(msg, fmt);                                                                                           \
        return g_host->error_set(code, msg);                                                                           \
    }

/* f(params) { return the program's f(args); } */
#define VP_FORWARD(ret, f, params, args)                                                                               \
    ret f params { return g_host->f args; }
#define VP_FORWARD_VOID(f, params, args)                                                                               \
    void f params { g_host->f args; }

#endif
