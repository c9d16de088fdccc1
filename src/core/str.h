/* Small string helpers. */
#ifndef T2S_CORE_STR_H
#define T2S_CORE_STR_H

/* A malloc'd copy of s; NULL for NULL (and when out of memory: tell the two apart by s). */
char *t2s_strdup(const char *s);

#endif
