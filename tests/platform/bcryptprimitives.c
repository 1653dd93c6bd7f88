/*
 * A stand-in for Windows' bcryptprimitives.dll, for the tests under Wine only.
 *
 * Rust's standard library on Windows imports ProcessPrng from bcryptprimitives.dll (Windows 10
 * and later have it; it seeds std's hash maps). Wine 8.0, the one Debian 12 ships, has no such
 * DLL, so an FMU's DLL would not load there at all. tests/python/test_platforms.py builds this
 * file with mingw-w64 and puts it beside the test master's .exe (the first folder Windows
 * searches for a DLL's imports); on Windows itself the system's DLL is the one loaded and this
 * file plays no part. ProcessPrng's contract: fill the buffer with random bytes, return TRUE.
 */
#include <windows.h>
#include <ntsecapi.h> /* RtlGenRandom (advapi32's SystemFunction036) */

__declspec(dllexport) BOOL WINAPI ProcessPrng(PBYTE data, SIZE_T length) {
    while (length > 0) {
        ULONG chunk = length > 0x10000000 ? 0x10000000 : (ULONG)length;
        if (!RtlGenRandom(data, chunk)) return FALSE;
        data += chunk;
        length -= chunk;
    }
    return TRUE;
}
