// Placeholder replaced by the identification module (see identification/README.md).
#ifndef SAFEQP_IDENT_VERIFY_H_
#define SAFEQP_IDENT_VERIFY_H_
#endif  // SAFEQP_IDENT_VERIFY_H_
