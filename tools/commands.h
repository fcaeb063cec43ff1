/*
 * commands.h: the rectcal subcommands, listed once.
 * X(name, function, one-line summary). Each cmd_<name>(argc, argv) lives
 * in tools/cmd_<name>.c, gets argv[0] = its own name, prints exactly one
 * JSON object on stdout (errors included), keeps human progress on
 * stderr, and returns the process exit status (tool_exit.h).
 */
#ifndef RECTCAL_COMMANDS_H
#define RECTCAL_COMMANDS_H

#define RECTCAL_COMMAND_LIST(X) \
    X(calibrate, cmd_calibrate, "calibrate from saved frames: detect the rectangle, then solve") \
    X(detect, cmd_detect, "find the rectangle in a frame: quad, edge points, scores") \
    X(render, cmd_render, "render frames and a truth file from a scene file")  \
    X(report, cmd_report, "draw a calibration as an SVG page") \
    X(solve, cmd_solve, "calibrate from observation files (.obs)")  \
    X(simulate, cmd_simulate, "write observation files from a scene file")  \
    X(undistort, cmd_undistort, "remap a frame to the ideal camera (straight lines)") \
    X(version, cmd_version, "print the version as JSON")

#define RECTCAL_COMMAND_DECL_(name, fn, summary) int fn(int argc, char **argv);
RECTCAL_COMMAND_LIST(RECTCAL_COMMAND_DECL_)
#undef RECTCAL_COMMAND_DECL_

#endif /* RECTCAL_COMMANDS_H */
