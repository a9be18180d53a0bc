/* The hash of the record builder's sources (orchestrator/log/logrec_lib.py), compiled in by setup.py. */
#ifndef DCW_LOGREC_HASH
#define DCW_LOGREC_HASH "unknown"
#endif

const char *dcw_logrec_hash(void) { return DCW_LOGREC_HASH; }
