/* pressctl: the command line for people and scripts. One program, one sub-command per area;
 * each area lives in its own file (pressctl_<area>.c). */
#include <stdio.h>
#include <string.h>

#include "press/opt.h"
#include "pressctl.h"

enum { O_HELP };

static const opt_t options[] = {OPT_HELP_ROW(O_HELP), OPT_END_ROW};

static const opt_spec_t spec = {
    "pressctl",
    "<command> [options]",
    "\n"
    "  size [--config FILE] [--profile FILE] [--json] [--csv FILE] [--plots DIR] [--select]\n"
    "                          motor and reducer sizing (the paper's Section 6)\n"
    "  profile check FILE... [--config FILE] [--json]\n"
    "                          validate profiles against the press\n"
    "  profile list [--json]   the runtime's stored profiles with their figures\n"
    "  profile delete NAME     remove a stored profile from the runtime\n"
    "  upload FILE [--activate]\n"
    "                          upload a profile to a running press-runtime (stored; with\n"
    "                          --activate also selected: active now, or at the next TDC\n"
    "                          while the cam runs)\n"
    "  cmd power-on|power-off|home|start [--strokes N|--continuous]|stop|halt|\n"
    "      quick-stop|estop|reset|select NAME|reset-stats (the cycle's timing statistics)|\n"
    "      delete NAME|\n"
    "      learn on|off|reset (the forming force learned from stroke to stroke)\n"
    "  status [--json]         the runtime's status, its timing and every active alarm\n"
    "                          with its message\n"
    "  watch [--seconds S]     live terminal view at 10 Hz (until Ctrl-C, or S seconds)\n"
    "  record --seconds S --out FILE.csv\n"
    "                          every PressState for S seconds, a CSV row each\n"
    "\n"
    "`pressctl COMMAND --help` lists the options of each command. The client commands take\n"
    "--press ID (default press-1), --domain N (default $PRESS_DOMAIN or 0), --timeout S (how\n"
    "long to wait for the runtime, default 5), --dds-config FILE and --security DIR/ROLE\n"
    "(after the command).",
    options,
    "exit codes: 0 ok, 1 checks failed / refused, 2 usage or input error, 3 no runtime "
    "answered",
    OPT_STOP_AT_WORD};

int main(int argc, char **argv)
{
    opt_parser_t p;
    if (opt_init(&p, &spec) != OPT_OK) {
        fprintf(stderr, "%s\n", p.err);
        return 2;
    }
    const char *v;
    for (int id; (id = opt_next(&p, argc, argv, &v)) != OPT_END;) {
        if (id == O_HELP) {
            opt_print_help(&spec, stdout);
            return 0;
        }
        fprintf(stderr, "%s\n", p.err); /* OPT_ERROR */
        return 2;
    }
    int k = opt_index(); /* the command and its own arguments: argv[k..] */
    if (k >= argc) {
        opt_print_help(&spec, stderr);
        return 2;
    }
    const char *c = argv[k];
    if (strcmp(c, "size") == 0)
        return pressctl_size_main(argc - k, argv + k);
    if (strcmp(c, "profile") == 0)
        return pressctl_profile_main(argc - k, argv + k);
    if (strcmp(c, "upload") == 0 || strcmp(c, "cmd") == 0 || strcmp(c, "status") == 0 ||
        strcmp(c, "watch") == 0 || strcmp(c, "record") == 0)
        return pressctl_client_main(argc - k, argv + k);
    fprintf(stderr, "pressctl: unknown command '%s' (see pressctl --help)\n", c);
    return 2;
}
