// placeholder: filled by the tests of this area
