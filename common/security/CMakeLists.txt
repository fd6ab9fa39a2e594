# DDS Security identities: the site PKI's layout and the checks a service runs on its files
# before it joins the domain (OpenSSL), and each service's participant options.
find_package(OpenSSL REQUIRED)
add_library(stewart_security identity.cc)
target_link_libraries(stewart_security PUBLIC stewart_dds stewart_config PRIVATE OpenSSL::Crypto)
stewart_set_warnings(stewart_security)
