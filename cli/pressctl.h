/* The sub-commands of pressctl; argv[0] is the sub-command's name. Exit codes: 0 ok, 1 checks
 * failed or refused, 2 usage or input error, 3 no runtime answered. */
#ifndef PRESSCTL_H
#define PRESSCTL_H

int pressctl_size_main(int argc, char **argv);    /* pressctl_size.c */
int pressctl_profile_main(int argc, char **argv); /* pressctl_profile.c */
int pressctl_client_main(int argc,
                         char **argv); /* pressctl_client.c: upload cmd status watch record */

#endif
