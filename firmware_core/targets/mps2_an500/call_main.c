/* The reset handler is C++, and ISO C++ forbids calling main; C does not. */
int main(void);
int sf_call_main(void) { return main(); }
