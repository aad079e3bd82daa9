/* A freestanding C kernel for the clang interoperability test: globals in .data, .bss and
 * .rodata, float math, a jump table, calls across objects, and atomics. */
typedef unsigned int u32;

extern void host_print_int(int v); /* defined in start.s */

float weights[4] = {0.25f, 0.5f, 0.125f, 0.125f};
static u32 counter;
u32 histogram[16];
const char message[] = "machrt";

static float dot3(const float *a, const float *b) {
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

__attribute__((noinline)) int classify(int x) {
    switch (x & 7) {
    case 0: return 11;
    case 1: return 23;
    case 2: return 37;
    case 3: return 41;
    case 4: return 53;
    case 5: return 67;
    default: return -1;
    }
}

__attribute__((noinline)) float shade(const float *n, const float *l, float albedo) {
    float c = dot3(n, l);
    if (c < 0.0f) c = 0.0f;
    float s = 0.0f;
    for (int i = 0; i < 4; i++) s += weights[i] * c;
    return albedo * s / (1.0f + c);
}

int main(int tid) {
    float n[3] = {0.0f, 1.0f, 0.0f}, l[3] = {0.6f, 0.8f, 0.0f};
    float v = shade(n, l, 0.9f);
    int acc = (int)(v * 1000.0f);
    for (int i = 0; i < 16; i++) {
        histogram[i] += (u32)classify(i + tid);
        acc += message[i % 6];
    }
    __atomic_fetch_add(&counter, 1u, __ATOMIC_RELAXED);
    host_print_int(acc);
    return acc + (int)counter;
}
