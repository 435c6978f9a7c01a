/* test_cell_tool: helpers for the cell's integration scripts (tests/test_cell_*.sh,
 * tests/test_pressctl_*.sh).
 *
 *   test_cell_tool domain CMD ARG...   reserves a free DDS domain id (pdds_domain_reserve, held
 *                                      until CMD ends), runs CMD with PRESS_DOMAIN set to it and
 *                                      exits with CMD's status
 *   test_cell_tool check FILE.json EXPR...
 *                                      checks keys of a JSON object: "key<v", "key>v", "key=v"
 *                                      (numbers) or "key==text" (strings); prints each check and
 *                                      exits 1 when one fails
 *   test_cell_tool csv FILE.csv        checks that every line of a CSV has the header's number
 *                                      of fields (a torn last line without newline is allowed);
 *                                      prints the number of rows
 *   test_cell_tool plant-fault CODE    raises drive fault CODE in press-plant (press-1 on
 *                                      $PRESS_DOMAIN) through PlantControl, waiting up to 10 s
 *                                      for the plant's reader */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cjson/cJSON.h>

#include "press_dds.h"

static int run_in_domain(char **argv)
{
    int fd = -1;
    int id = pdds_domain_reserve(1, 99, &fd);
    if (id < 0) {
        fprintf(stderr, "test_cell_tool: no free domain id in [1, 99]\n");
        return 2;
    }
    char buf[16];
    snprintf(buf, sizeof buf, "%d", id);
    setenv("PRESS_DOMAIN", buf, 1);
    pid_t pid = fork();
    if (pid == 0) {
        execvp(argv[0], argv);
        fprintf(stderr, "test_cell_tool: %s: %s\n", argv[0], strerror(errno));
        _exit(127);
    }
    int st = 0;
    while (waitpid(pid, &st, 0) < 0 && errno == EINTR)
        ;
    close(fd);
    return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
}

static int check_json(const char *path, int n, char **exprs)
{
    FILE *f = fopen(path, "r");
    if (f == NULL) {
        fprintf(stderr, "check: %s: %s\n", path, strerror(errno));
        return 2;
    }
    static char buf[1 << 16];
    size_t len = fread(buf, 1, sizeof buf - 1, f);
    fclose(f);
    buf[len] = '\0';
    cJSON *o = cJSON_Parse(buf);
    if (o == NULL) {
        fprintf(stderr, "check: %s: not JSON\n", path);
        return 2;
    }
    int failed = 0;
    for (int i = 0; i < n; i++) {
        char key[128];
        const char *e = exprs[i];
        size_t k = strcspn(e, "<>=");
        if (k == 0 || k >= sizeof key || e[k] == '\0') {
            fprintf(stderr, "check: bad expression '%s'\n", e);
            failed++;
            continue;
        }
        memcpy(key, e, k);
        key[k] = '\0';
        char op = e[k];
        bool str = op == '=' && e[k + 1] == '=';
        const char *val = e + k + (str ? 2 : 1);
        const cJSON *it = cJSON_GetObjectItemCaseSensitive(o, key);
        bool ok = false;
        char got[128] = "(missing)";
        if (it != NULL && str && cJSON_IsString(it)) {
            snprintf(got, sizeof got, "%s", it->valuestring);
            ok = strcmp(it->valuestring, val) == 0;
        } else if (it != NULL && !str && cJSON_IsNumber(it)) {
            double v = strtod(val, NULL);
            snprintf(got, sizeof got, "%.9g", it->valuedouble);
            ok = op == '<'   ? it->valuedouble < v
                 : op == '>' ? it->valuedouble > v
                             : it->valuedouble == v;
        }
        printf("check %-40s %-12s %s\n", e, got, ok ? "ok" : "FAILED");
        failed += !ok;
    }
    cJSON_Delete(o);
    return failed ? 1 : 0;
}

static int check_csv(const char *path)
{
    FILE *f = fopen(path, "r");
    if (f == NULL) {
        fprintf(stderr, "csv: %s: %s\n", path, strerror(errno));
        return 2;
    }
    char *line = NULL;
    size_t cap = 0;
    ssize_t len;
    long cols = -1, rows = 0, lineno = 0;
    int rc = 0;
    while ((len = getline(&line, &cap, f)) > 0) {
        lineno++;
        long c = 1;
        for (ssize_t i = 0; i < len; i++)
            c += line[i] == ',';
        bool complete = line[len - 1] == '\n';
        if (cols < 0) {
            cols = c;
            continue;
        }
        if (c != cols) {
            int next = fgetc(f);
            if (!complete && next == EOF)
                break; /* a torn last line: the kill came mid-row */
            fprintf(stderr, "csv: %s: line %ld has %ld fields, the header %ld\n", path, lineno, c,
                    cols);
            rc = 1;
            break;
        }
        rows++;
    }
    free(line);
    fclose(f);
    if (cols < 0) {
        fprintf(stderr, "csv: %s: no header\n", path);
        return 1;
    }
    printf("%ld\n", rows);
    return rc;
}

/* PlantControl with raise_fault; every other field as a plant without faults has them. */
static int plant_fault(const char *code)
{
    const char *d = getenv("PRESS_DOMAIN");
    dds_entity_t pp = pdds_participant(d ? atoi(d) : pdds_domain_from_env(-1));
    dds_entity_t wr = pp < 0 ? pp : pdds_writer(pp, PDDS_PLANT_CONTROL);
    if (wr < 0 || pdds_wait_matched_writer(wr, 1, 10000) != DDS_RETCODE_OK) {
        fprintf(stderr, "test_cell_tool: no press-plant reads PlantControl\n");
        return 1;
    }
    press_PlantControl c;
    memset(&c, 0, sizeof c);
    pdds_strlcpy(c.press_id, "press-1", sizeof c.press_id);
    c.force_scale = 1.0;
    c.seq = (uint32_t)getpid();
    c.raise_fault = (uint16_t)strtoul(code, NULL, 0);
    dds_return_t rc = dds_write(wr, &c);
    dds_sleepfor(DDS_MSECS(500)); /* reliable: let it be delivered before the participant goes */
    dds_delete(pp);
    return rc == 0 ? 0 : 1;
}

int main(int argc, char **argv)
{
    if (argc == 3 && strcmp(argv[1], "plant-fault") == 0)
        return plant_fault(argv[2]);
    if (argc >= 3 && strcmp(argv[1], "domain") == 0)
        return run_in_domain(argv + 2);
    if (argc >= 4 && strcmp(argv[1], "check") == 0)
        return check_json(argv[2], argc - 3, argv + 3);
    if (argc == 3 && strcmp(argv[1], "csv") == 0)
        return check_csv(argv[2]);
    fprintf(stderr, "usage: test_cell_tool domain CMD... | check FILE EXPR... | csv FILE\n");
    return 2;
}
