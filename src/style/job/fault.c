/* Fault points for the kill tests (fault.h): T2S_FAULT names one point, and the process kills
 * itself with SIGKILL there, as a crash or kill -9 would. Depends on nothing but libc, so the
 * checkpoint writer can call it in the parser-only fuzz build too. */
#define _POSIX_C_SOURCE 200809L
#include "style/job/fault.h"

#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

void stz_fault_point(const char *point, int n)
{
    const char *f = getenv("T2S_FAULT");
    if (!f) return;
    char want[96];
    snprintf(want, sizeof want, "%s:%d", point, n);
    if (!strcmp(f, want)) raise(SIGKILL);
}

void stz_fault_count(const char *point)
{
    enum { MAX_POINTS = 8 };
    static struct { char name[32]; int passes; } seen[MAX_POINTS];
    const char *f = getenv("T2S_FAULT");
    const char *hash = f ? strchr(f, '#') : NULL;
    if (!hash || (size_t)(hash - f) != strlen(point) || strncmp(f, point, strlen(point))) return;
    int i = 0;
    while (i < MAX_POINTS && seen[i].name[0] && strcmp(seen[i].name, point)) i++;
    if (i == MAX_POINTS) return;
    snprintf(seen[i].name, sizeof seen[i].name, "%s", point);
    if (++seen[i].passes == atoi(hash + 1)) raise(SIGKILL);
}

