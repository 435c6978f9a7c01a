/* bridge_tls_compat: what Debian's civetweb 1.15 needs of OpenSSL 3 to serve TLS.
 *
 * civetweb does not link OpenSSL: it dlopen()s "libssl.so" and looks its functions up by name.
 * One of the names it asks for, SSL_get_peer_certificate, is a macro in OpenSSL 3 for
 * SSL_get1_peer_certificate and no longer an exported symbol, so civetweb ends up calling a NULL
 * pointer on the first TLS connection (seen: SIGSEGV in a civetweb worker).
 *
 * This file is built as a shared library whose SONAME is "libssl.so", which depends on the real
 * libssl.so.3 and adds the missing name. press-hmi-bridge is linked against it, so it is loaded
 * at start; civetweb's dlopen("libssl.so") then returns this already loaded object (the loader
 * matches the SONAME), and dlsym() on it finds this function here and every other one in the
 * real libssl.so.3 it depends on. Both functions return a new reference that the caller frees
 * (OpenSSL 3 only renamed the function to say so), so the semantics are the same. */
#include <openssl/ssl.h>

#undef SSL_get_peer_certificate
X509 *SSL_get_peer_certificate(const SSL *s);

X509 *SSL_get_peer_certificate(const SSL *s)
{
    return SSL_get1_peer_certificate(s);
}
