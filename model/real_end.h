/* model/real_end.h - undo model/real_begin.h (no include guard). */
#undef real_t
#undef NAME
#undef RC
#undef R_SQRT
#undef R_SIN
#undef R_COS
#undef R_ATAN2
#undef R_ASIN
#undef R_FABS
