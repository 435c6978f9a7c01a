/* pressctl: the command line for people and scripts. One program, one sub-command per area;
 * each area lives in its own file (pressctl_<area>.c). */
#include <stdio.h>
#include <string.h>

#include "pressctl.h"

static void usage(FILE *f)
{
    fprintf(
        f,
        "usage: pressctl <command> [options]\n"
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
        "client commands take --press ID (default press-1), --domain N (default\n"
        "$PRESS_DOMAIN or 0), --timeout S (how long to wait for the runtime, default 5),\n"
        "--dds-config FILE and --security DIR/ROLE (after the command).\n"
        "exit codes: 0 ok, 1 checks failed / refused, 2 usage or input error, 3 no runtime "
        "answered\n");
}

int main(int argc, char **argv)
{
    if (argc < 2 || strcmp(argv[1], "--help") == 0 || strcmp(argv[1], "-h") == 0) {
        usage(argc < 2 ? stderr : stdout);
        return argc < 2 ? 2 : 0;
    }
    const char *c = argv[1];
    if (strcmp(c, "size") == 0)
        return pressctl_size_main(argc - 1, argv + 1);
    if (strcmp(c, "profile") == 0)
        return pressctl_profile_main(argc - 1, argv + 1);
    if (strcmp(c, "upload") == 0 || strcmp(c, "cmd") == 0 || strcmp(c, "status") == 0 ||
        strcmp(c, "watch") == 0 || strcmp(c, "record") == 0)
        return pressctl_client_main(argc - 1, argv + 1);
    fprintf(stderr, "pressctl: unknown command '%s'\n", c);
    usage(stderr);
    return 2;
}
