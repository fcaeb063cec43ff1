/*
 * status.c: names, messages and classes of the library's status codes,
 * all generated from RECTCAL_STATUS_LIST in rectcal/core.h.
 */
#include "rectcal/core.h"

#define NAME_(e, name, cls, msg) name,
static const char *const status_names[] = {RECTCAL_STATUS_LIST(NAME_)};
#undef NAME_

#define MSG_(e, name, cls, msg) msg,
static const char *const status_messages[] = {RECTCAL_STATUS_LIST(MSG_)};
#undef MSG_

#define CLASS_(e, name, cls, msg) RECTCAL_CLASS_##cls,
static const rectcal_status_class_t status_classes[] = {RECTCAL_STATUS_LIST(CLASS_)};
#undef CLASS_

/* One unsigned comparison: arm-none-eabi makes enums as small as their
 * range (AAPCS short enums), where a test for >= 0 is always true and
 * warns (-Wtype-limits). */
static int status_valid(rectcal_status_t s)
{
    return (unsigned)s < (unsigned)RECTCAL_STATUS_COUNT;
}

const char *rectcal_status_name(rectcal_status_t s)
{
    return status_valid(s) ? status_names[s] : "unknown";
}

const char *rectcal_status_str(rectcal_status_t s)
{
    return status_valid(s) ? status_messages[s] : "unknown status code";
}

rectcal_status_class_t rectcal_status_class(rectcal_status_t s)
{
    return status_valid(s) ? status_classes[s] : RECTCAL_CLASS_INPUT;
}
