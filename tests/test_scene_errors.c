#include "check.h"
int main(void) { return check_exit("test_scene_errors"); }
