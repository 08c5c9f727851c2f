/* One run of samples k..kend in one brick: the body of march_tmpl.h's loop, included twice
 * there with VR_SAMPLE_RUN set to the clamping or the interior sampler (no include guard). */
        for (; k <= kend; k++) {
            float kf = (float)k, u[3];
            u[0] = s.uo[0] + kf * s.ud[0];
            u[1] = s.uo[1] + kf * s.ud[1];
            u[2] = s.uo[2] + kf * s.ud[2];
            float v = VR_SAMPLE_RUN(g, u[0], u[1], u[2]);
            float al, c0, c1, c2;
            if (VR_PREINT(j)) {
                float x = (v - tlo) * pscale;
                if (!(x > 0)) x = 0;
                if (x > ptop) x = ptop;
                int i = (int)x;
                if (i > VR_PI_N - 2) i = VR_PI_N - 2;
                float f = x - (float)i;
                /* row: the segment's front value (sample k-1), column: its back (k) */
                const float *r0 = ptab + 4 * ((size_t)pi * VR_PI_N + (size_t)i), *r1 = r0 + 4 * VR_PI_N;
                float e[4];
                for (int c = 0; c < 4; c++) {
                    float a0 = r0[c] + (r0[4 + c] - r0[c]) * f;
                    float a1 = r1[c] + (r1[4 + c] - r1[c]) * f;
                    e[c] = a0 + (a1 - a0) * pf;
                }
                pi = i;
                pf = f;
                al = e[3];
                if (!(al > 0)) continue;
                c0 = e[0];
                c1 = e[1];
                c2 = e[2];
            } else {
                float x = (v - tlo) * scale;
                if (!(x > 0)) x = 0;
                if (x > top) x = top;
                int i = (int)x;
                if (i > VR_TAB_N - 2) i = VR_TAB_N - 2;
                float f = x - (float)i;
                const float *e0 = tab + 4 * i, *e1 = e0 + 4;
                al = e0[3] + (e1[3] - e0[3]) * f;
                if (!(al > 0)) continue;
                c0 = e0[0] + (e1[0] - e0[0]) * f;
                c1 = e0[1] + (e1[1] - e0[1]) * f;
                c2 = e0[2] + (e1[2] - e0[2]) * f;
            }
            if (VR_SHADE(j)) {
                float gr[3];
                if (VR_PREINT(j)) {
                    /* the segment's light: the gradient at its middle */
                    float kh = (float)k - 0.5f;
                    u[0] = s.uo[0] + kh * s.ud[0];
                    u[1] = s.uo[1] + kh * s.ud[1];
                    u[2] = s.uo[2] + kh * s.ud[2];
                }
                VR_GRAD(g, u, gr);
                double n[3] = { gr[0], gr[1], gr[2] }, lf[3];
                double l = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
                for (int a = 0; a < 3; a++) n[a] = l > 1e-12 ? n[a] / l : 0.0;
                vr_light(j, n, lf);
                c0 *= (float)lf[0];
                c1 *= (float)lf[1];
                c2 *= (float)lf[2];
            }
            float w = 1.0f - A;
            C0 += w * c0;
            C1 += w * c1;
            C2 += w * c2;
            A += w * al;
            if (A >= ert) {
                st->terminated++;
                looked -= kend - k;
                goto done;
            }
        }
