# Writes the bytes of IN as a C array NAME (and NAME_size) into OUT: the build's way of shipping
# a data file inside the executable (cmake -DIN=... -DOUT=... -DNAME=... -P embed.cmake).
file(READ "${IN}" hex HEX)
string(LENGTH "${hex}" digits)
math(EXPR bytes "${digits} / 2")
string(REGEX REPLACE "([0-9a-f][0-9a-f])" "0x\\1," body "${hex}")
string(REGEX REPLACE "((0x..,){32})" "\\1\n" body "${body}")
file(WRITE "${OUT}.tmp" "/* generated from ${IN} by embed.cmake */\n#include <stddef.h>\n"
     "const unsigned char ${NAME}[${bytes} + 1] = {\n${body}0};\n"
     "const size_t ${NAME}_size = ${bytes};\n")
file(RENAME "${OUT}.tmp" "${OUT}")
