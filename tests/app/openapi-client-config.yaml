# openapi-python-client's configuration for the generated-client test (tests/app/test_client.py):
# the package's name, no post hooks (no formatter is run on the generated code), enums as Literals
package_name_override: hexarot_client
project_name_override: hexarot-client
post_hooks: []
literal_enums: true
