/* `text2scene info FILE`: the provenance of an exported glb (src/app/info_file.c). */
#ifndef T2S_APP_INFO_FILE_H
#define T2S_APP_INFO_FILE_H

/* Prints the file's asset.extras (and the build record of the run's summary.json next to it);
 * returns the exit code. */
int app_info_file(const char *path, int json);

#endif
