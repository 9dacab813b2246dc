#include "ident/verify.h"
